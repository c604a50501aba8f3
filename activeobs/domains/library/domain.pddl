; The library domain of Xiao, Yang and Mao (2023): a robot fetches books from shelves and places
; them on tables. Costs are in deciseconds: travel-cost is the robot's travel time between two
; locations, set per problem; fetch and place have constant costs (their durations do not depend on
; the order of deliveries, so they never change which plan is cheapest).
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
    :parameters (?b - book ?s - shelf)
    :precondition (and (robot-at ?s) (on ?b ?s) (hand-empty))
    :effect (and (not (on ?b ?s)) (holding ?b) (not (hand-empty))
                 (increase (total-cost) 1)))

  (:action place
    :parameters (?b - book ?t - table)
    :precondition (and (robot-at ?t) (holding ?b))
    :effect (and (on ?b ?t) (not (holding ?b)) (hand-empty)
                 (increase (total-cost) 1))))
