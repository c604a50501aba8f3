; A hospital: medicine kept in pharmacy cabinets, patients in rooms. The robot takes medicines
; from cabinets into its cart's drawers and gives each to its patient, in whatever room the
; patient is. The cart holds them all, so no plan frees its hands by giving a medicine to the
; wrong patient. Costs are
; deciseconds, set per problem.
(define (domain hospital)
  (:requirements :strips :typing :action-costs)
  (:types
    location medicine patient - object
    spot - location
    cabinet room - spot)
  (:constants
    here - location) ; where the robot is when that is not a spot (the start, a corridor)
  (:predicates
    (robot-at ?l - location)
    (in ?m - medicine ?c - cabinet)
    (at ?p - patient ?r - room)
    (carrying ?m - medicine)
    (given ?m - medicine ?p - patient))
  (:functions
    (travel-cost ?from - location ?to - location) - number
    (take-cost) - number
    (give-cost) - number
    (total-cost) - number)

  (:action goto_cabinet
    :parameters (?from - location ?to - cabinet)
    :precondition (robot-at ?from)
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (travel-cost ?from ?to))))

  (:action goto_room
    :parameters (?from - location ?to - room)
    :precondition (robot-at ?from)
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (travel-cost ?from ?to))))

  (:action take
    :parameters (?m - medicine ?c - cabinet)
    :precondition (and (robot-at ?c) (in ?m ?c))
    :effect (and (not (in ?m ?c)) (carrying ?m)
                 (increase (total-cost) (take-cost))))

  (:action give
    :parameters (?m - medicine ?p - patient ?r - room)
    :precondition (and (robot-at ?r) (at ?p ?r) (carrying ?m))
    :effect (and (given ?m ?p) (not (carrying ?m))
                 (increase (total-cost) (give-cost)))))
