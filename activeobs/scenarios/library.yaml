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
schema_version: 1
name: library
description: Paper library, three deliveries, books 2 and 3 moved by readers before the run.
seed: 7

world:
  room: {width_m: 16.0, height_m: 10.0, door_x_m: 4.5, door_width_m: 1.2}
  furniture:
    - {name: shelf_1, kind: shelf, center: [0.2, 2.5], size_m: [0.4, 1.2], face: east}
    - {name: shelf_2, kind: shelf, center: [0.2, 7.0], size_m: [0.4, 1.2], face: east}
    - {name: shelf_3, kind: shelf, center: [3.5, 9.8], size_m: [1.2, 0.4], face: south}
    - {name: shelf_4, kind: shelf, center: [11.0, 9.8], size_m: [1.2, 0.4], face: south}
    - {name: shelf_5, kind: shelf, center: [15.8, 7.0], size_m: [0.4, 1.2], face: west}
    - {name: shelf_6, kind: shelf, center: [15.8, 2.5], size_m: [0.4, 1.2], face: west}
    - {name: table_1, kind: table, center: [10.0, 3.5], size_m: [1.2, 0.8], face: south}
    - {name: table_2, kind: table, center: [2.8, 4.8], size_m: [1.2, 0.8], face: west}
    - {name: table_3, kind: table, center: [12.5, 6.0], size_m: [0.8, 1.2], face: west}
    - {name: table_4, kind: table, center: [3.6, 6.9], size_m: [1.2, 0.8], face: north}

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

durations:
  scan_s: 8.0
  fetch_s: 25.0
  fetch_failed_s: 20.0
  place_s: 12.0
  jitter_fraction: 0.05

# Table 2 of the paper: maximum execution time per behavior (null: unbounded).
limits:
  goto_shelf_s: 70.0
  goto_table_s: 70.0
  fetch_s: 60.0
  place_s: 30.0
  verify_s: 15.0
  search_s: null

books:
  - {name: book_1, marker_id: 1, place: shelf_1}
  - {name: book_2, marker_id: 2, place: shelf_2}
  - {name: book_3, marker_id: 3, place: shelf_3}

# What the robot believes at t = 0. Books 2 and 3 were seen 15 minutes ago, so their confidence
# has decayed below the threshold; book 1 was seen just now.
knowledge:
  threshold: 0.6
  default_half_life_s: 600.0
  half_life_s: {on: 600.0}
  prior:
    - {book: book_1, place: shelf_1, confidence: 0.95, age_s: 0.0}
    - {book: book_2, place: shelf_2, confidence: 0.9, age_s: 900.0}
    - {book: book_3, place: shelf_3, confidence: 0.9, age_s: 900.0}

# Before the run, readers move book 2 to shelf 3 and book 3 to shelf 6.
readers:
  events:
    - {t_s: 0.0, book: book_2, from: shelf_2, to: shelf_3}
    - {t_s: 0.0, book: book_3, from: shelf_3, to: shelf_6}

tasks:
  - {book: book_1, to: table_4}
  - {book: book_2, to: table_2}
  - {book: book_3, to: table_3}

search_order: [shelf_6, shelf_5, shelf_4, shelf_3, shelf_2, shelf_1]

scheduling:
  safety_margin_s: 5.0
  max_detour_s: 18.0
  tick_s: 0.5
