# The robot last saw book_1 on shelf_a 15 minutes ago (its belief has decayed below the
# threshold); a reader has since put it on shelf_c. book_2 is where the robot believes.
schema_version: 2
name: missing_book
description: One book is missing from its believed place; the believed place is stale.
seed: 3
domain: library
simulator: world

world:
  room: {width_m: 9.0, height_m: 6.0, door_x_m: 4.5, door_width_m: 1.2}
  place_types:
    shelf: {slots: 5, occludes: true, surface: face}
    table: {slots: 3, occludes: false, surface: top}
  places:
    - {name: shelf_a, type: shelf, center: [0.2, 3.0], size_m: [0.4, 1.2], face: east}
    - {name: shelf_b, type: shelf, center: [8.8, 3.0], size_m: [0.4, 1.2], face: west}
    - {name: shelf_c, type: shelf, center: [4.5, 5.8], size_m: [1.2, 0.4], face: south}
    - {name: table_a, type: table, center: [4.5, 2.5], size_m: [1.2, 0.8], face: south}

robot:
  start: {x_m: 4.5, y_m: 0.8, yaw_deg: 90.0}
  standoff_m: 0.5

objects:
  - {name: book_1, type: book, marker_id: 1, at: shelf_a}
  - {name: book_2, type: book, marker_id: 2, at: shelf_b}

knowledge:
  threshold: 0.6
  half_life_s: {on: 600.0}
  prior:
    - {fact: "on(book_1, shelf_a)", confidence: 0.9, age_s: 900.0}
    - {fact: "on(book_2, shelf_b)", confidence: 0.95, age_s: 0.0}

movers:
  events:
    - {t_s: 0.0, object: book_1, from: shelf_a, to: shelf_c}

tasks:
  - on(book_1, table_a)
  - on(book_2, table_a)

search_order: [shelf_b, shelf_c, shelf_a]
