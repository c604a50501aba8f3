# The ward of the agent tests (see domain.pddl).
robot:
  at: robot-at
  here: here
  initial: ["hand-empty()"]

costs:
  travel: travel-cost
  units_per_s: 10

observables:
  stored: {object: m, place: c}  # medicine in a cabinet
  at: {object: p, place: r}  # a patient in a room

task_behaviors:
  goto:
    skill: navigate
    target: to
    travel: [from, to]
    limit_s: 120.0
  take:
    skill: pick
    target: c
    args: {object: m, place: c}
    duration_s: 10.0
    limit_s: 30.0
  give:
    skill: place
    target: r
    args: {object: m, place: r, recipient: p}
    duration_s: 5.0
    limit_s: 20.0

observation_behaviors:
  search:
    duration_s: 6.0
    trigger: a step needs where a medicine or a patient is, and nobody knows
    result: the place where it is seen; absence at each place covered without seeing it
  verify:
    duration_s: 6.0
    limit_s: 12.0
    trigger: a step needs where something is, and the belief is stale
    result: the belief refreshed if seen there; its absence there if the place is covered
