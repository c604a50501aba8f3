# The robot last saw book_1 on shelf_a 15 minutes ago (its belief has decayed below the
# threshold); a reader has since put it on shelf_c. book_2 is where the robot believes.
schema_version: 1
name: missing_book
description: One book is missing from its believed place; the believed place is stale.
seed: 3

world:
  room: {width_m: 9.0, height_m: 6.0, door_x_m: 4.5, door_width_m: 1.2}
  furniture:
    - {name: shelf_a, kind: shelf, center: [0.2, 3.0], size_m: [0.4, 1.2], face: east}
    - {name: shelf_b, kind: shelf, center: [8.8, 3.0], size_m: [0.4, 1.2], face: west}
    - {name: shelf_c, kind: shelf, center: [4.5, 5.8], size_m: [1.2, 0.4], face: south}
    - {name: table_a, kind: table, center: [4.5, 2.5], size_m: [1.2, 0.8], face: south}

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
