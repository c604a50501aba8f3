; The library domain of Xiao, Yang and Mao (2023): a robot fetches books from shelves and places
; them on tables. Costs are in deciseconds, set per problem: travel-cost is the robot's travel time
; between two locations, fetch-cost and place-cost the nominal durations of those behaviors (a
; plan that puts a book down on the way and fetches it again pays for both).
(define (domain library)
  (:requirements :strips :typing :action-costs)
  (:types
    location book - object
    furniture - location
    shelf table - furniture)
  (:constants
    here - location) ; where the robot is when that is not a place (the start pose, mid-path)
  (:predicates
    (robot-at ?l - location)
    (on ?b - book ?p - furniture)
    (holding ?b - book)
    (hand-empty))
  (:functions
    (travel-cost ?from - location ?to - location) - number
    (fetch-cost) - number
    (place-cost) - number
    (total-cost) - number)

  (:action goto_shelf
    :parameters (?from - location ?to - shelf)
    :precondition (robot-at ?from)
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (travel-cost ?from ?to))))

  (:action goto_table
    :parameters (?from - location ?to - table)
    :precondition (robot-at ?from)
    :effect (and (not (robot-at ?from)) (robot-at ?to)
                 (increase (total-cost) (travel-cost ?from ?to))))

  (:action fetch
    :parameters (?b - book ?p - furniture) ; from any place a book can lie on, tables too
    :precondition (and (robot-at ?p) (on ?b ?p) (hand-empty))
    :effect (and (not (on ?b ?p)) (holding ?b) (not (hand-empty))
                 (increase (total-cost) (fetch-cost))))

  (:action place
    :parameters (?b - book ?t - table)
    :precondition (and (robot-at ?t) (holding ?b))
    :effect (and (on ?b ?t) (not (holding ?b)) (hand-empty)
                 (increase (total-cost) (place-cost)))))
