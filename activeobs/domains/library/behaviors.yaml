# How the actions of domain.pddl run on the robot, and the observation behaviors of the domain.
# The durations and limits are Table 2 of the paper; a scenario may override them by name
# (durations_s, limits_s). See docs/domains.md for every key.
robot:
  at: robot-at
  here: here
  initial: ["hand-empty()"]

costs:
  travel: travel-cost
  units_per_s: 10  # PDDL costs are integers: deciseconds

observables:
  on: {object: b, place: p}  # on(?b - book, ?p - furniture): a book lies on one place at a time

task_behaviors:
  goto_shelf:
    skill: navigate
    target: to
    travel: [from, to]
    limit_s: 70.0
  goto_table:
    skill: navigate
    target: to
    travel: [from, to]
    limit_s: 70.0
  fetch:
    skill: pick
    target: p
    args: {object: b, place: p}
    duration_s: 25.0
    limit_s: 60.0
    cost: fetch-cost
  place:
    skill: place
    target: t
    args: {object: b, place: t}
    duration_s: 12.0
    limit_s: 30.0
    cost: place-cost

observation_behaviors:
  search:
    duration_s: 8.0
    limit_s: null
    trigger: a task step needs on(?b, ?p) and no place of ?b is believed
    result: on(?b, ?p) where ?b is seen; not on(?b, ?p) for each place covered without seeing it
  verify:
    duration_s: 8.0
    limit_s: 15.0
    trigger: a task step needs on(?b, ?p) and its confidence is below the threshold
    result: on(?b, ?p) refreshed if ?b is seen there; not on(?b, ?p) if ?p is covered without it

# Deliveries with capacity 1 (one book in the gripper): the `ortools-routing` planner orders
# them as a routing problem, for libraries where PDDL search is too slow.
routing: {goal: on, pick: fetch, drop: place}

plugin: activeobs.domains.library.domain:LibraryDomain
