# The library of Xiao, Yang and Mao (2023), section 5: a robot delivers three books that readers
# have moved. Coordinates in metres, origin at the south-west corner, x east, y north.
#
# Shelves are numbered clockwise seen from above: 1 and 2 on the west wall (south to north),
# 3 and 4 on the north wall (west to east), 5 and 6 on the east wall (north to south).
# The exhaustive search order is counterclockwise from shelf 6.
#
# The paper places book 3 on shelf 6 in its setup (Fig. 11) and on shelf 5 in its summary of the
# true state; we use shelf 6.
#
# Layout constraint the paper's story needs: the leg from shelf 1 to table 4 passes table 2 and
# comes within camera reach of shelves 2 and 3, so the robot can verify both on the way.
# The door (the robot's start) is at x = 4.5 m: from the middle of the south wall the
# cost-optimal plan fetches book 2 first, and the story needs book 1 first.
schema_version: 2
name: library
description: Paper library, three deliveries, books 2 and 3 moved by readers before the run.
seed: 7
domain: library
simulator: world

world:
  room: {width_m: 16.0, height_m: 10.0, door_x_m: 4.5, door_width_m: 1.2}
  # Shelves block the camera and hold books along their face; tables hold them on their top.
  place_types:
    shelf: {slots: 5, occludes: true, surface: face}
    table: {slots: 3, occludes: false, surface: top}
  # 1.2 m wide shelves: one scan from the fetch pose covers a whole shelf in a 60° view.
  places:
    - {name: shelf_1, type: shelf, center: [0.2, 2.5], size_m: [0.4, 1.2], face: east}
    - {name: shelf_2, type: shelf, center: [0.2, 7.0], size_m: [0.4, 1.2], face: east}
    - {name: shelf_3, type: shelf, center: [3.5, 9.8], size_m: [1.2, 0.4], face: south}
    - {name: shelf_4, type: shelf, center: [11.0, 9.8], size_m: [1.2, 0.4], face: south}
    - {name: shelf_5, type: shelf, center: [15.8, 7.0], size_m: [0.4, 1.2], face: west}
    - {name: shelf_6, type: shelf, center: [15.8, 2.5], size_m: [0.4, 1.2], face: west}
    - {name: table_1, type: table, center: [10.0, 3.5], size_m: [1.2, 0.8], face: south}
    - {name: table_2, type: table, center: [2.8, 4.8], size_m: [1.2, 0.8], face: west}
    - {name: table_3, type: table, center: [12.5, 6.0], size_m: [0.8, 1.2], face: west}
    - {name: table_4, type: table, center: [3.6, 6.9], size_m: [1.2, 0.8], face: north}

robot:
  radius_m: 0.3
  linear_speed_mps: 0.3
  angular_speed_radps: 0.8
  standoff_m: 0.5
  start: {x_m: 4.5, y_m: 0.8, yaw_deg: 90.0}

camera:
  fov_deg: 60.0
  range_m: 3.0
  max_view_angle_deg: 60.0
  miss_probability: 0.0
  false_positive_rate: 0.0

# Table 2 of the paper: maximum execution time per behavior (null: unbounded). The durations are
# ours (the paper gives none): a scan 8 s, a fetch 25 s, placing a book 12 s.
durations_s: {fetch: 25.0, place: 12.0, search: 8.0, verify: 8.0}
limits_s: {goto_shelf: 70.0, goto_table: 70.0, fetch: 60.0, place: 30.0, verify: 15.0, search: null}

simulation:
  jitter_fraction: 0.05  # ±5 %, so that the ten runs of a scheme differ
  absent_attempt_s: 20.0  # a fetch of a book that is not there fails after 20 s

objects:
  - {name: book_1, type: book, marker_id: 1, at: shelf_1}
  - {name: book_2, type: book, marker_id: 2, at: shelf_2}
  - {name: book_3, type: book, marker_id: 3, at: shelf_3}

# What the robot believes at t = 0. Books 2 and 3 were seen 15 minutes ago, so their confidence
# has decayed below the threshold; book 1 was seen just now.
knowledge:
  threshold: 0.6
  default_half_life_s: 600.0
  half_life_s: {on: 600.0}
  prior:
    - {fact: "on(book_1, shelf_1)", confidence: 0.95, age_s: 0.0}
    - {fact: "on(book_2, shelf_2)", confidence: 0.9, age_s: 900.0}
    - {fact: "on(book_3, shelf_3)", confidence: 0.9, age_s: 900.0}

# Before the run, readers move book 2 to shelf 3 and book 3 to shelf 6.
movers:
  events:
    - {t_s: 0.0, object: book_2, from: shelf_2, to: shelf_3}
    - {t_s: 0.0, object: book_3, from: shelf_3, to: shelf_6}

tasks:
  - on(book_1, table_4)
  - on(book_2, table_2)
  - on(book_3, table_3)

search_order: [shelf_6, shelf_5, shelf_4, shelf_3, shelf_2, shelf_1]

scheduling:
  safety_margin_s: 5.0
  max_detour_s: 18.0
  tick_s: 0.5
