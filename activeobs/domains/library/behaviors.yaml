# How the actions of domain.pddl run on the robot, and the observation behaviors of the domain.
#
# task_behaviors: one entry per PDDL action.
#   skill       the robot skill that runs it (navigate, fetch, place)
#   target      the parameter naming where the robot must be for it
#   travel      [from, to]: its duration is the travel time between these parameters, or
#   duration    a field of the scenario's `durations` (fetch_s, place_s, ...)
#   limit       a field of the scenario's `limits`: its maximum execution time
#   observable  predicates of its preconditions the robot can check with its camera
#   serves      (navigation) behaviors a trip is made for: the trip relies on the observable
#               preconditions of the next such step at its target
# observation_behaviors: search (pi_s) and verify (pi_o).
#   target      the predicate the observation establishes
#   trigger     when it is needed; result: what it reports (both for people and tools)
#   skill, duration, limit as above
task_behaviors:
  goto_shelf:
    skill: navigate
    target: to
    travel: [from, to]
    limit: goto_shelf_s
    serves: [fetch]
  goto_table:
    skill: navigate
    target: to
    travel: [from, to]
    limit: goto_table_s
    serves: [fetch]
  fetch:
    skill: fetch
    target: p
    duration: fetch_s
    limit: fetch_s
    observable: [on]
  place:
    skill: place
    target: t
    duration: place_s
    limit: place_s

observation_behaviors:
  search:
    target: on
    skill: scan
    duration: scan_s
    limit: search_s
    trigger: a task step needs on(?b, ?p) and no place of ?b is believed
    result: on(?b, ?p) where ?b is seen; not on(?b, ?p) for each place covered without seeing it
  verify:
    target: on
    skill: scan
    duration: scan_s
    limit: verify_s
    trigger: a task step needs on(?b, ?p) and its confidence is below the threshold
    result: on(?b, ?p) refreshed if ?b is seen there; not on(?b, ?p) if ?p is covered without it
