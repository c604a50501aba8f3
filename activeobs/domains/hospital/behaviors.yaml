# The hospital's behaviors. A medicine lies in one cabinet, a patient is in one room at a time;
# both are observed (a cabinet's label, a patient's wristband tag). Giving hands the medicine to
# the patient, who must be in the room. Durations and limits are defaults a scenario may override.
robot:
  at: robot-at
  here: here
  initial: []

costs:
  travel: travel-cost
  units_per_s: 10

observables:
  in: {object: m, place: c}
  at: {object: p, place: r}

task_behaviors:
  goto_cabinet:
    skill: navigate
    target: to
    travel: [from, to]
    limit_s: 120.0
  goto_room:
    skill: navigate
    target: to
    travel: [from, to]
    limit_s: 120.0
  take:
    skill: pick
    target: c
    args: {object: m, place: c}
    duration_s: 20.0
    limit_s: 45.0
    cost: take-cost
  give:
    skill: place
    target: r
    args: {object: m, place: r, recipient: p}
    duration_s: 15.0
    limit_s: 40.0
    cost: give-cost

observation_behaviors:
  search:
    duration_s: 6.0
    limit_s: null
    trigger: a step needs in(?m, ?c) or at(?p, ?r) and nothing says where ?m or ?p is
    result: the fact where the tag is read; its negation for every place covered without it
  verify:
    duration_s: 6.0
    limit_s: 20.0
    trigger: a step relies on in(?m, ?c) or at(?p, ?r) and its confidence is below the threshold
    result: the fact refreshed if the tag is read there; its negation if the place is covered without it
