# The agent tests' second domain: medicine goes from a cabinet to patients who may walk
# between rooms. Not a benchmark: just enough world for the ward's facts to be checked.
schema_version: 2
name: ward
description: Two deliveries of medicine to patients; two observable predicates.
domain: .

world:
  room: {width_m: 12.0, height_m: 6.0}
  place_types:
    cabinet: {slots: 4, occludes: true, surface: face}
    room: {slots: 2, occludes: false, surface: top}
  places:
    - {name: cabinet_1, type: cabinet, center: [1.0, 0.2], size_m: [1.2, 0.4], face: north}
    - {name: room_1, type: room, center: [3.0, 5.0], size_m: [2.0, 1.0], face: south, region: ward_a}
    - {name: room_2, type: room, center: [6.0, 5.0], size_m: [2.0, 1.0], face: south, region: ward_a}
    - {name: room_3, type: room, center: [10.0, 5.0], size_m: [2.0, 1.0], face: south, region: ward_b}

robot:
  start: {x_m: 6.0, y_m: 1.5}

objects:
  - {name: med_1, type: medicine, marker_id: 1, at: cabinet_1}
  - {name: patient_1, type: patient, marker_id: 2, at: room_1}
  - {name: med_2, type: medicine, marker_id: 3, at: cabinet_1}
  - {name: patient_2, type: patient, marker_id: 4, at: room_2}

knowledge:
  half_life_s: {stored: 3600.0, at: 300.0}
  prior:
    - {fact: "stored(med_1, cabinet_1)", confidence: 0.95}
    - {fact: "at(patient_1, room_1)", confidence: 0.9}
    - {fact: "stored(med_2, cabinet_1)", confidence: 0.95}
    - {fact: "at(patient_2, room_2)", confidence: 0.9}

tasks:
  - delivered(med_1, patient_1)
  - delivered(med_2, patient_2)
