# A hospital floor: a pharmacy with three cabinets at the west end, a corridor, and eight
# patient rooms in two wards (rooms 1, 2, 5, 6 in ward A; 3, 4, 7, 8 in ward B), each behind a
# door. The robot takes six medicines to six patients. Patients walk between rooms, so where a
# patient is, the destination of a delivery, goes stale in minutes: the robot must verify it,
# or search the patient's ward, then the other, when the patient is gone.
#
# Chosen values (no paper gives them), with their reason:
# - at(patient, room) has a 3-minute half-life, in(medicine, cabinet) two hours: patients walk,
#   cabinets are restocked once a shift;
# - two patients moved before the run (the robot's belief about them is wrong) and one more at
#   t = 200 s; then someone walks every four minutes or so;
# - patient_6 was never seen: the robot must search for them;
# - a wide camera (90°, 4 m): a scan from a bed area's access pose covers both beds;
# - a bed area has two slots: two patients fit in a room;
# - the robot's cart has six drawers: it may carry every medicine of a round at once.
schema_version: 2
name: hospital
description: Hospital floor, 3 cabinets, 8 rooms in 2 wards, 6 deliveries to walking patients.
seed: 5
domain: hospital
simulator: world

world:
  room: {width_m: 26.0, height_m: 14.0}
  walls:
    - {start: [6.0, 5.0], end: [7.8, 5.0], thickness_m: 0.15}
    - {start: [9.2, 5.0], end: [12.8, 5.0], thickness_m: 0.15}
    - {start: [14.2, 5.0], end: [17.8, 5.0], thickness_m: 0.15}
    - {start: [19.2, 5.0], end: [22.8, 5.0], thickness_m: 0.15}
    - {start: [24.2, 5.0], end: [26.0, 5.0], thickness_m: 0.15}
    - {start: [6.0, 9.0], end: [7.8, 9.0], thickness_m: 0.15}
    - {start: [9.2, 9.0], end: [12.8, 9.0], thickness_m: 0.15}
    - {start: [14.2, 9.0], end: [17.8, 9.0], thickness_m: 0.15}
    - {start: [19.2, 9.0], end: [22.8, 9.0], thickness_m: 0.15}
    - {start: [24.2, 9.0], end: [26.0, 9.0], thickness_m: 0.15}
    - {start: [6.0, 0.0], end: [6.0, 4.925], thickness_m: 0.15}
    - {start: [6.0, 9.075], end: [6.0, 14.0], thickness_m: 0.15}
    - {start: [11.0, 0.0], end: [11.0, 4.925], thickness_m: 0.15}
    - {start: [11.0, 9.075], end: [11.0, 14.0], thickness_m: 0.15}
    - {start: [16.0, 0.0], end: [16.0, 4.925], thickness_m: 0.15}
    - {start: [16.0, 9.075], end: [16.0, 14.0], thickness_m: 0.15}
    - {start: [21.0, 0.0], end: [21.0, 4.925], thickness_m: 0.15}
    - {start: [21.0, 9.075], end: [21.0, 14.0], thickness_m: 0.15}
  place_types:
    cabinet: {slots: 4, occludes: true, surface: face}
    room: {slots: 2, occludes: false, surface: top}
  places:
    - {name: cabinet_1, type: cabinet, center: [0.25, 4.0], size_m: [0.5, 1.4], face: east, region: pharmacy}
    - {name: cabinet_2, type: cabinet, center: [0.25, 7.0], size_m: [0.5, 1.4], face: east, region: pharmacy}
    - {name: cabinet_3, type: cabinet, center: [0.25, 10.0], size_m: [0.5, 1.4], face: east, region: pharmacy}
    - {name: room_1, type: room, center: [8.5, 12.3], size_m: [2.6, 1.2], face: south, region: ward_a}
    - {name: room_5, type: room, center: [8.5, 1.7], size_m: [2.6, 1.2], face: north, region: ward_a}
    - {name: room_2, type: room, center: [13.5, 12.3], size_m: [2.6, 1.2], face: south, region: ward_a}
    - {name: room_6, type: room, center: [13.5, 1.7], size_m: [2.6, 1.2], face: north, region: ward_a}
    - {name: room_3, type: room, center: [18.5, 12.3], size_m: [2.6, 1.2], face: south, region: ward_b}
    - {name: room_7, type: room, center: [18.5, 1.7], size_m: [2.6, 1.2], face: north, region: ward_b}
    - {name: room_4, type: room, center: [23.5, 12.3], size_m: [2.6, 1.2], face: south, region: ward_b}
    - {name: room_8, type: room, center: [23.5, 1.7], size_m: [2.6, 1.2], face: north, region: ward_b}

robot:
  radius_m: 0.3
  linear_speed_mps: 0.5
  angular_speed_radps: 1.0
  standoff_m: 0.5
  carry_capacity: 6
  start: {x_m: 3.0, y_m: 7.0, yaw_deg: 0.0}

camera: {fov_deg: 90.0, range_m: 4.0, max_view_angle_deg: 70.0, miss_probability: 0.0, false_positive_rate: 0.0}

durations_s: {take: 20.0, give: 15.0, search: 6.0, verify: 6.0}
limits_s: {goto_cabinet: 120.0, goto_room: 120.0, take: 45.0, give: 40.0, verify: 20.0, search: null}

simulation: {jitter_fraction: 0.05, absent_attempt_s: 10.0}

objects:
  - {name: med_1, type: medicine, marker_id: 1, at: cabinet_1}
  - {name: med_2, type: medicine, marker_id: 2, at: cabinet_1}
  - {name: med_3, type: medicine, marker_id: 3, at: cabinet_2}
  - {name: med_4, type: medicine, marker_id: 4, at: cabinet_2}
  - {name: med_5, type: medicine, marker_id: 5, at: cabinet_3}
  - {name: med_6, type: medicine, marker_id: 6, at: cabinet_3}
  - {name: patient_1, type: patient, marker_id: 101, at: room_1}
  - {name: patient_2, type: patient, marker_id: 102, at: room_2}
  - {name: patient_3, type: patient, marker_id: 103, at: room_3}
  - {name: patient_4, type: patient, marker_id: 104, at: room_6}
  - {name: patient_5, type: patient, marker_id: 105, at: room_7}
  - {name: patient_6, type: patient, marker_id: 106, at: room_8}

knowledge:
  threshold: 0.6
  default_half_life_s: 600.0
  half_life_s: {in: 7200.0, at: 180.0}
  prior:
    - {fact: "in(med_1, cabinet_1)", confidence: 0.95, age_s: 600.0}
    - {fact: "in(med_2, cabinet_1)", confidence: 0.95, age_s: 600.0}
    - {fact: "in(med_3, cabinet_2)", confidence: 0.95, age_s: 600.0}
    - {fact: "in(med_4, cabinet_2)", confidence: 0.95, age_s: 600.0}
    - {fact: "in(med_5, cabinet_3)", confidence: 0.95, age_s: 600.0}
    - {fact: "in(med_6, cabinet_3)", confidence: 0.95, age_s: 600.0}
    - {fact: "at(patient_1, room_1)", confidence: 0.95, age_s: 30.0}
    - {fact: "at(patient_2, room_2)", confidence: 0.95, age_s: 60.0}
    - {fact: "at(patient_3, room_3)", confidence: 0.95, age_s: 120.0}
    - {fact: "at(patient_4, room_6)", confidence: 0.95, age_s: 30.0}
    - {fact: "at(patient_5, room_7)", confidence: 0.95, age_s: 300.0}

movers:
  events:
    - {t_s: 0.0, object: patient_2, from: room_2, to: room_5}
    - {t_s: 0.0, object: patient_5, from: room_7, to: room_4}
    - {t_s: 200.0, object: patient_3, from: room_3, to: room_4}
  # Patients walk: one every four minutes or so, to any room.
  stochastic: {rate_per_s: 0.004, objects: [patient_1, patient_2, patient_3, patient_4, patient_5, patient_6]}

tasks:
  - given(med_1, patient_1)
  - given(med_2, patient_2)
  - given(med_3, patient_3)
  - given(med_4, patient_4)
  - given(med_5, patient_5)
  - given(med_6, patient_6)

scheduling:
  safety_margin_s: 5.0
  max_detour_s: 20.0
  tick_s: 0.5
