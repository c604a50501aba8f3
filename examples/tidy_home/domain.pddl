; A home: toys lie around on the floor, the sofa, a bed; the robot picks them up one at a time
; and puts each away in its toy box. Where a toy lies is what the robot observes (a tag on the
; toy), and children move toys between the robot's looks. Costs are deciseconds, set per
; problem: travel-cost the travel time of a trip, pick-cost and put-cost the behaviors' nominal
; durations.
(define (domain tidy-home)
  (:requirements :strips :typing :action-costs)
  (:types
    location toy - object
    spot - location          ; somewhere the robot can stand and toys can lie
    area box - spot)         ; where toys lie around, where they belong
  (:constants
    here - location)         ; the robot's position when it is at no spot (the start)
  (:predicates
    (robot-at ?l - location)
    (lies ?t - toy ?s - spot) ; observable: the toy first, one spot at a time
    (holding ?t - toy)
    (hand-empty))
  (:functions
    (travel-cost ?from - location ?to - location) - number
    (pick-cost) - number
    (put-cost) - number
    (total-cost) - number)

  (:action go
    :parameters (?from - location ?to - spot)
    :precondition (robot-at ?from)
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (travel-cost ?from ?to))))

  (:action pick_up
    :parameters (?t - toy ?a - area)
    :precondition (and (robot-at ?a) (lies ?t ?a) (hand-empty))
    :effect (and (not (lies ?t ?a)) (holding ?t) (not (hand-empty))
                 (increase (total-cost) (pick-cost))))

  (:action put_away
    :parameters (?t - toy ?b - box)
    :precondition (and (robot-at ?b) (holding ?t))
    :effect (and (lies ?t ?b) (not (holding ?t)) (hand-empty)
                 (increase (total-cost) (put-cost)))))
