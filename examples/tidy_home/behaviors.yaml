# How the actions of domain.pddl run on the robot, and what the robot can observe.
# Every key is described in docs/domains.md. Durations and limits are defaults: a scenario may
# override them per behavior name (durations_s, limits_s).
robot:
  at: robot-at            # predicate(location): where the robot is
  here: here              # the constant for "at no spot"
  initial: ["hand-empty()"]  # the robot's own facts at the start

costs:
  travel: travel-cost     # function(from, to) the planner pays for a trip
  units_per_s: 10         # PDDL costs are integers: 10 units a second (deciseconds)

observables:
  lies: {object: t, place: s}   # lies(?t - toy, ?s - spot): a toy lies at one spot at a time

task_behaviors:           # one entry per PDDL action
  go:
    skill: navigate
    target: to            # the parameter naming where the robot goes
    travel: [from, to]    # it takes the travel time between these two
    limit_s: 90.0         # its maximum execution time
  pick_up:
    skill: pick
    target: a             # where the robot must be
    args: {object: t, place: a}
    duration_s: 12.0      # its nominal duration
    limit_s: 30.0
    cost: pick-cost       # the PDDL function set to that duration
  put_away:
    skill: place
    target: b
    args: {object: t, place: b}
    duration_s: 8.0
    limit_s: 20.0
    cost: put-cost

observation_behaviors:
  search:                 # pi_s: look for a toy nobody knows the place of
    duration_s: 5.0
    limit_s: null
    trigger: a step needs lies(?t, ?s) and no spot of ?t is believed
    result: lies(?t, ?s) where the toy's tag is read; not lies(?t, ?s) for spots covered without it
  verify:                 # pi_o: check a belief that may have gone stale
    duration_s: 5.0
    limit_s: 15.0
    trigger: a step needs lies(?t, ?s) and its confidence is below the threshold
    result: lies(?t, ?s) refreshed if the tag is read there; not lies(?t, ?s) if ?s is covered without it

# Optional: a PddlDomain subclass with hooks of its own, here in a file of this folder.
# Delete this line (and tidy.py) and the domain runs on PddlDomain alone.
plugin: tidy.py:TidyHome
