; A small ward for the agent tests: the robot takes medicine from a cabinet to a patient, who may
; have walked to another room. Two observable predicates locate two kinds of object, no predicate
; is called `on` (nothing may assume one), and a goal (delivered) is a fact no scan can see.
(define (domain ward)
  (:requirements :strips :typing :action-costs)
  (:types
    location medicine patient - object
    cabinet room - location)
  (:constants
    here - location)
  (:predicates
    (robot-at ?l - location)
    (stored ?m - medicine ?c - cabinet)
    (at ?p - patient ?r - room)
    (holding ?m - medicine)
    (hand-empty)
    (delivered ?m - medicine ?p - patient))
  (:functions
    (travel-cost ?from - location ?to - location) - number
    (total-cost) - number)

  (:action goto
    :parameters (?from - location ?to - location)
    :precondition (robot-at ?from)
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (travel-cost ?from ?to))))

  (:action take
    :parameters (?m - medicine ?c - cabinet)
    :precondition (and (robot-at ?c) (stored ?m ?c) (hand-empty))
    :effect (and (not (stored ?m ?c)) (holding ?m) (not (hand-empty))))

  (:action give
    :parameters (?m - medicine ?p - patient ?r - room)
    :precondition (and (robot-at ?r) (at ?p ?r) (holding ?m))
    :effect (and (delivered ?m ?p) (not (holding ?m)) (hand-empty))))
