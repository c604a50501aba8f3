# missing_book with noise: the camera misses a visible marker with probability 0.2 and every skill
# duration is scaled by a seeded draw in [0.9, 1.1]. Different seeds, different runs.
schema_version: 1
name: noisy
description: missing_book with a camera that misses markers and jittered skill durations.
seed: 3

world:
  room: {width_m: 9.0, height_m: 6.0, door_x_m: 4.5, door_width_m: 1.2}
  furniture:
    - {name: shelf_a, kind: shelf, center: [0.2, 3.0], size_m: [0.4, 1.2], face: east}
    - {name: shelf_b, kind: shelf, center: [8.8, 3.0], size_m: [0.4, 1.2], face: west}
    - {name: shelf_c, kind: shelf, center: [4.5, 5.8], size_m: [1.2, 0.4], face: south}
    - {name: table_a, kind: table, center: [4.5, 2.5], size_m: [1.2, 0.8], face: south}

camera:
  miss_probability: 0.2

durations:
  jitter_fraction: 0.1

robot:
  start: {x_m: 4.5, y_m: 0.8, yaw_deg: 90.0}
  standoff_m: 0.5

books:
  - {name: book_1, marker_id: 1, place: shelf_a}
  - {name: book_2, marker_id: 2, place: shelf_b}

knowledge:
  threshold: 0.6
  half_life_s: {on: 600.0}
  prior:
    - {book: book_1, place: shelf_a, confidence: 0.9, age_s: 900.0}
    - {book: book_2, place: shelf_b, confidence: 0.95, age_s: 0.0}

readers:
  events:
    - {t_s: 0.0, book: book_1, from: shelf_a, to: shelf_c}

tasks:
  - {book: book_1, to: table_a}
  - {book: book_2, to: table_a}

search_order: [shelf_b, shelf_c, shelf_a]
