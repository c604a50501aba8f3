# The warehouse's behaviors. One navigation (drive) for racks and docks alike; a parcel is
# stored in one bay at a time. Durations and limits are defaults a scenario may override.
robot:
  at: robot-at
  here: here
  initial: ["gripper-free()"]

costs:
  travel: travel-cost
  units_per_s: 10

observables:
  stored: {object: p, place: b}

task_behaviors:
  drive:
    skill: navigate
    target: to
    travel: [from, to]
    limit_s: 120.0
  pick:
    skill: pick
    target: b
    args: {object: p, place: b}
    duration_s: 15.0
    limit_s: 40.0
    cost: pick-cost
  drop:
    skill: place
    target: d
    args: {object: p, place: d}
    duration_s: 10.0
    limit_s: 30.0
    cost: drop-cost

observation_behaviors:
  search:
    duration_s: 6.0
    limit_s: null
    trigger: a step needs stored(?p, ?b) and no bay of ?p is believed
    result: stored(?p, ?b) where the parcel's tag is read; not stored(?p, ?b) for bays covered without it
  verify:
    duration_s: 6.0
    limit_s: 15.0
    trigger: a step needs stored(?p, ?b) and its confidence is below the threshold
    result: stored(?p, ?b) refreshed if the tag is read there; not stored(?p, ?b) if ?b is covered without it

# Deliveries with capacity 1 (one parcel in the gripper): the `ortools-routing` planner orders
# them as a routing problem.
routing: {goal: stored, pick: pick, drop: drop}
