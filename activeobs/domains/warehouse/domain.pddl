; A warehouse: parcels stored in bays (racks and docks); the robot drives to a bay, picks a parcel
; it believes is there, and drops it at a dock. Costs are deciseconds, set per problem: travel-cost
; the travel time between two locations, pick-cost and drop-cost the behaviors' nominal durations.
(define (domain warehouse)
  (:requirements :strips :typing :action-costs)
  (:types
    location parcel - object
    bay - location
    rack dock - bay)
  (:constants
    here - location) ; where the robot is when that is not a bay (the start, mid-aisle)
  (:predicates
    (robot-at ?l - location)
    (stored ?p - parcel ?b - bay)
    (carrying ?p - parcel)
    (gripper-free))
  (:functions
    (travel-cost ?from - location ?to - location) - number
    (pick-cost) - number
    (drop-cost) - number
    (total-cost) - number)

  (:action drive
    :parameters (?from - location ?to - bay)
    :precondition (robot-at ?from)
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (travel-cost ?from ?to))))

  (:action pick
    :parameters (?p - parcel ?b - bay)
    :precondition (and (robot-at ?b) (stored ?p ?b) (gripper-free))
    :effect (and (not (stored ?p ?b)) (carrying ?p) (not (gripper-free))
                 (increase (total-cost) (pick-cost))))

  (:action drop ; at a dock: racks are the workers' to fill
    :parameters (?p - parcel ?d - dock)
    :precondition (and (robot-at ?d) (carrying ?p))
    :effect (and (stored ?p ?d) (not (carrying ?p)) (gripper-free)
                 (increase (total-cost) (drop-cost)))))
