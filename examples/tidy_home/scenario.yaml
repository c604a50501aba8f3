# A small flat: a living room (west) and a kids' room (east), with a door between them. The robot
# puts three toys away. It saw the ball on the rug a moment ago; it saw the teddy on the sofa a
# quarter of an hour ago, and a child has since taken it to the bed, so the robot's belief is
# stale and wrong; nobody has seen the blocks, so the robot must search for them.
schema_version: 2
name: tidy-home
description: A two-room flat, 6 spots, 3 toys to put away; one moved, one never seen.
seed: 1
domain: .            # this folder: a path is relative to this file; or a registered name
simulator: world

world:
  room: {width_m: 10.0, height_m: 7.0}
  walls:             # the wall between the rooms, with a door at y = 3.0-4.2 m
    - {start: [6.0, 0.0], end: [6.0, 3.0], thickness_m: 0.12}
    - {start: [6.0, 4.2], end: [6.0, 7.0], thickness_m: 0.12}
  place_types:       # the domain's types (area, box): what every spot of a type is like
    area: {slots: 3, occludes: false, surface: top}
    box: {slots: 4, occludes: false, surface: top}
  places:
    - {name: sofa, type: area, center: [2.5, 6.5], size_m: [2.0, 0.8], face: south, region: living}
    - {name: rug, type: area, center: [2.5, 3.0], size_m: [1.6, 1.0], face: north, region: living}
    - {name: box_living, type: box, center: [0.4, 1.0], size_m: [0.6, 0.6], face: east, region: living}
    - {name: bed, type: area, center: [9.0, 5.8], size_m: [1.8, 2.2], face: west, region: kids}
    - {name: play_mat, type: area, center: [8.5, 1.2], size_m: [1.4, 1.0], face: north, region: kids}
    - {name: box_kids, type: box, center: [6.6, 6.5], size_m: [0.6, 0.6], face: south, region: kids}

robot:
  radius_m: 0.25
  linear_speed_mps: 0.4
  angular_speed_radps: 1.0
  standoff_m: 0.4
  carry_capacity: 1
  start: {x_m: 4.0, y_m: 1.0, yaw_deg: 90.0}

camera: {fov_deg: 90.0, range_m: 3.5, max_view_angle_deg: 70.0}

# Overrides of behaviors.yaml, by behavior name (optional).
durations_s: {pick_up: 12.0, put_away: 8.0}
limits_s: {go: 90.0}

objects:
  - {name: ball, type: toy, marker_id: 1, at: rug}
  - {name: teddy, type: toy, marker_id: 2, at: sofa}
  - {name: blocks, type: toy, marker_id: 3, at: play_mat}

knowledge:
  threshold: 0.6
  half_life_s: {lies: 600.0}
  prior:
    - {fact: "lies(ball, rug)", confidence: 0.95, age_s: 10.0}
    - {fact: "lies(teddy, sofa)", confidence: 0.95, age_s: 900.0}

movers:
  events:
    - {t_s: 0.0, object: teddy, from: sofa, to: bed}

tasks:
  - lies(ball, box_living)
  - lies(teddy, box_kids)
  - lies(blocks, box_kids)
