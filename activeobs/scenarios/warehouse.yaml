# A warehouse: 30 racks in five aisles, 4 docks on the south wall, 40 parcels, 15 deliveries.
# Workers move parcels from rack to rack: six were put in another bay before the run (the
# robot's knowledge of them is wrong), three wanted ones are moved during it, and workers keep
# moving parcels at random. Coordinates in metres, origin at the south-west corner.
#
# Chosen values (no paper gives them), with their reason:
# - racks 2.4 x 0.5 m, four slots, in rows 3 m apart: 2.5 m aisles, wider than the robot;
#   the robot reads a parcel's tag from the aisle in front of the rack;
# - a faster robot than the library's (0.8 m/s), as warehouse robots are, with a 4 m, 70°
#   camera: one scan covers a rack from its access pose;
# - parcels go stale with a 30-minute half-life: workers move them often enough for an
#   hour-old belief to be doubtful;
# - drive limit 120 s: the longest drive across the floor takes about 50 s;
# - the search looks first in the aisle where the parcel was last known (regions);
# - deliveries are planned by the OR-Tools router (one parcel at a time): a replan over 40
#   parcels takes it tens of milliseconds, Fast Downward 0.3-0.8 s (benchmarks/bench_domains.py).
schema_version: 2
name: warehouse
description: Warehouse, 30 racks, 4 docks, 40 parcels, 15 deliveries; workers move parcels.
seed: 11
domain: warehouse
simulator: world
planner: ortools-routing

world:
  room: {width_m: 30.0, height_m: 20.0}
  place_types:
    rack: {slots: 4, occludes: true, surface: face}
    dock: {slots: 6, occludes: false, surface: top}
  places:
    - {name: rack_11, type: rack, center: [3.0, 5.5], size_m: [2.4, 0.5], face: south, region: aisle_1}
    - {name: rack_12, type: rack, center: [7.5, 5.5], size_m: [2.4, 0.5], face: south, region: aisle_1}
    - {name: rack_13, type: rack, center: [12.0, 5.5], size_m: [2.4, 0.5], face: south, region: aisle_1}
    - {name: rack_14, type: rack, center: [16.5, 5.5], size_m: [2.4, 0.5], face: south, region: aisle_1}
    - {name: rack_15, type: rack, center: [21.0, 5.5], size_m: [2.4, 0.5], face: south, region: aisle_1}
    - {name: rack_16, type: rack, center: [25.5, 5.5], size_m: [2.4, 0.5], face: south, region: aisle_1}
    - {name: rack_21, type: rack, center: [3.0, 8.5], size_m: [2.4, 0.5], face: south, region: aisle_2}
    - {name: rack_22, type: rack, center: [7.5, 8.5], size_m: [2.4, 0.5], face: south, region: aisle_2}
    - {name: rack_23, type: rack, center: [12.0, 8.5], size_m: [2.4, 0.5], face: south, region: aisle_2}
    - {name: rack_24, type: rack, center: [16.5, 8.5], size_m: [2.4, 0.5], face: south, region: aisle_2}
    - {name: rack_25, type: rack, center: [21.0, 8.5], size_m: [2.4, 0.5], face: south, region: aisle_2}
    - {name: rack_26, type: rack, center: [25.5, 8.5], size_m: [2.4, 0.5], face: south, region: aisle_2}
    - {name: rack_31, type: rack, center: [3.0, 11.5], size_m: [2.4, 0.5], face: south, region: aisle_3}
    - {name: rack_32, type: rack, center: [7.5, 11.5], size_m: [2.4, 0.5], face: south, region: aisle_3}
    - {name: rack_33, type: rack, center: [12.0, 11.5], size_m: [2.4, 0.5], face: south, region: aisle_3}
    - {name: rack_34, type: rack, center: [16.5, 11.5], size_m: [2.4, 0.5], face: south, region: aisle_3}
    - {name: rack_35, type: rack, center: [21.0, 11.5], size_m: [2.4, 0.5], face: south, region: aisle_3}
    - {name: rack_36, type: rack, center: [25.5, 11.5], size_m: [2.4, 0.5], face: south, region: aisle_3}
    - {name: rack_41, type: rack, center: [3.0, 14.5], size_m: [2.4, 0.5], face: south, region: aisle_4}
    - {name: rack_42, type: rack, center: [7.5, 14.5], size_m: [2.4, 0.5], face: south, region: aisle_4}
    - {name: rack_43, type: rack, center: [12.0, 14.5], size_m: [2.4, 0.5], face: south, region: aisle_4}
    - {name: rack_44, type: rack, center: [16.5, 14.5], size_m: [2.4, 0.5], face: south, region: aisle_4}
    - {name: rack_45, type: rack, center: [21.0, 14.5], size_m: [2.4, 0.5], face: south, region: aisle_4}
    - {name: rack_46, type: rack, center: [25.5, 14.5], size_m: [2.4, 0.5], face: south, region: aisle_4}
    - {name: rack_51, type: rack, center: [3.0, 17.5], size_m: [2.4, 0.5], face: south, region: aisle_5}
    - {name: rack_52, type: rack, center: [7.5, 17.5], size_m: [2.4, 0.5], face: south, region: aisle_5}
    - {name: rack_53, type: rack, center: [12.0, 17.5], size_m: [2.4, 0.5], face: south, region: aisle_5}
    - {name: rack_54, type: rack, center: [16.5, 17.5], size_m: [2.4, 0.5], face: south, region: aisle_5}
    - {name: rack_55, type: rack, center: [21.0, 17.5], size_m: [2.4, 0.5], face: south, region: aisle_5}
    - {name: rack_56, type: rack, center: [25.5, 17.5], size_m: [2.4, 0.5], face: south, region: aisle_5}
    - {name: dock_1, type: dock, center: [6.0, 0.5], size_m: [2.0, 1.0], face: north, region: docks}
    - {name: dock_2, type: dock, center: [12.0, 0.5], size_m: [2.0, 1.0], face: north, region: docks}
    - {name: dock_3, type: dock, center: [18.0, 0.5], size_m: [2.0, 1.0], face: north, region: docks}
    - {name: dock_4, type: dock, center: [24.0, 0.5], size_m: [2.0, 1.0], face: north, region: docks}

robot:
  radius_m: 0.35
  linear_speed_mps: 0.8
  angular_speed_radps: 1.2
  standoff_m: 0.4
  start: {x_m: 15.0, y_m: 2.5, yaw_deg: 90.0}

camera: {fov_deg: 70.0, range_m: 4.0, max_view_angle_deg: 65.0, miss_probability: 0.0, false_positive_rate: 0.0}

durations_s: {pick: 15.0, drop: 10.0, search: 6.0, verify: 6.0}
limits_s: {drive: 120.0, pick: 40.0, drop: 30.0, verify: 15.0, search: null}

simulation: {jitter_fraction: 0.05, absent_attempt_s: 10.0}

objects:
  - {name: parcel_01, type: parcel, marker_id: 100, at: rack_33}
  - {name: parcel_02, type: parcel, marker_id: 101, at: rack_54}
  - {name: parcel_03, type: parcel, marker_id: 102, at: rack_36}
  - {name: parcel_04, type: parcel, marker_id: 103, at: rack_54}
  - {name: parcel_05, type: parcel, marker_id: 104, at: rack_56}
  - {name: parcel_06, type: parcel, marker_id: 105, at: rack_51}
  - {name: parcel_07, type: parcel, marker_id: 106, at: rack_33}
  - {name: parcel_08, type: parcel, marker_id: 107, at: rack_33}
  - {name: parcel_09, type: parcel, marker_id: 108, at: rack_35}
  - {name: parcel_10, type: parcel, marker_id: 109, at: rack_54}
  - {name: parcel_11, type: parcel, marker_id: 110, at: rack_41}
  - {name: parcel_12, type: parcel, marker_id: 111, at: rack_21}
  - {name: parcel_13, type: parcel, marker_id: 112, at: rack_16}
  - {name: parcel_14, type: parcel, marker_id: 113, at: rack_52}
  - {name: parcel_15, type: parcel, marker_id: 114, at: rack_35}
  - {name: parcel_16, type: parcel, marker_id: 115, at: rack_34}
  - {name: parcel_17, type: parcel, marker_id: 116, at: rack_43}
  - {name: parcel_18, type: parcel, marker_id: 117, at: rack_42}
  - {name: parcel_19, type: parcel, marker_id: 118, at: rack_52}
  - {name: parcel_20, type: parcel, marker_id: 119, at: rack_16}
  - {name: parcel_21, type: parcel, marker_id: 120, at: rack_14}
  - {name: parcel_22, type: parcel, marker_id: 121, at: rack_33}
  - {name: parcel_23, type: parcel, marker_id: 122, at: rack_24}
  - {name: parcel_24, type: parcel, marker_id: 123, at: rack_15}
  - {name: parcel_25, type: parcel, marker_id: 124, at: rack_13}
  - {name: parcel_26, type: parcel, marker_id: 125, at: rack_41}
  - {name: parcel_27, type: parcel, marker_id: 126, at: rack_53}
  - {name: parcel_28, type: parcel, marker_id: 127, at: rack_56}
  - {name: parcel_29, type: parcel, marker_id: 128, at: rack_46}
  - {name: parcel_30, type: parcel, marker_id: 129, at: rack_44}
  - {name: parcel_31, type: parcel, marker_id: 130, at: rack_12}
  - {name: parcel_32, type: parcel, marker_id: 131, at: rack_43}
  - {name: parcel_33, type: parcel, marker_id: 132, at: rack_31}
  - {name: parcel_34, type: parcel, marker_id: 133, at: rack_34}
  - {name: parcel_35, type: parcel, marker_id: 134, at: rack_44}
  - {name: parcel_36, type: parcel, marker_id: 135, at: rack_51}
  - {name: parcel_37, type: parcel, marker_id: 136, at: rack_43}
  - {name: parcel_38, type: parcel, marker_id: 137, at: rack_44}
  - {name: parcel_39, type: parcel, marker_id: 138, at: rack_16}
  - {name: parcel_40, type: parcel, marker_id: 139, at: rack_43}

# The robot saw every parcel at some point in the last hour.
knowledge:
  threshold: 0.6
  default_half_life_s: 1800.0
  half_life_s: {stored: 1800.0}
  prior:
    - {fact: "stored(parcel_01, rack_33)", confidence: 0.95, age_s: 1200.0}
    - {fact: "stored(parcel_02, rack_54)", confidence: 0.95, age_s: 2400.0}
    - {fact: "stored(parcel_03, rack_36)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_04, rack_54)", confidence: 0.95, age_s: 1800.0}
    - {fact: "stored(parcel_05, rack_56)", confidence: 0.95, age_s: 600.0}
    - {fact: "stored(parcel_06, rack_51)", confidence: 0.95, age_s: 600.0}
    - {fact: "stored(parcel_07, rack_33)", confidence: 0.95, age_s: 2400.0}
    - {fact: "stored(parcel_08, rack_33)", confidence: 0.95, age_s: 300.0}
    - {fact: "stored(parcel_09, rack_35)", confidence: 0.95, age_s: 1200.0}
    - {fact: "stored(parcel_10, rack_54)", confidence: 0.95, age_s: 600.0}
    - {fact: "stored(parcel_11, rack_41)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_12, rack_21)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_13, rack_16)", confidence: 0.95, age_s: 1200.0}
    - {fact: "stored(parcel_14, rack_52)", confidence: 0.95, age_s: 2400.0}
    - {fact: "stored(parcel_15, rack_35)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_16, rack_34)", confidence: 0.95, age_s: 900.0}
    - {fact: "stored(parcel_17, rack_43)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_18, rack_42)", confidence: 0.95, age_s: 2400.0}
    - {fact: "stored(parcel_19, rack_52)", confidence: 0.95, age_s: 600.0}
    - {fact: "stored(parcel_20, rack_16)", confidence: 0.95, age_s: 900.0}
    - {fact: "stored(parcel_21, rack_14)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_22, rack_33)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_23, rack_24)", confidence: 0.95, age_s: 2400.0}
    - {fact: "stored(parcel_24, rack_15)", confidence: 0.95, age_s: 1800.0}
    - {fact: "stored(parcel_25, rack_13)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_26, rack_41)", confidence: 0.95, age_s: 300.0}
    - {fact: "stored(parcel_27, rack_53)", confidence: 0.95, age_s: 300.0}
    - {fact: "stored(parcel_28, rack_56)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_29, rack_46)", confidence: 0.95, age_s: 900.0}
    - {fact: "stored(parcel_30, rack_44)", confidence: 0.95, age_s: 900.0}
    - {fact: "stored(parcel_31, rack_12)", confidence: 0.95, age_s: 1800.0}
    - {fact: "stored(parcel_32, rack_43)", confidence: 0.95, age_s: 900.0}
    - {fact: "stored(parcel_33, rack_31)", confidence: 0.95, age_s: 900.0}
    - {fact: "stored(parcel_34, rack_34)", confidence: 0.95, age_s: 0.0}
    - {fact: "stored(parcel_35, rack_44)", confidence: 0.95, age_s: 1200.0}
    - {fact: "stored(parcel_36, rack_51)", confidence: 0.95, age_s: 1800.0}
    - {fact: "stored(parcel_37, rack_43)", confidence: 0.95, age_s: 300.0}
    - {fact: "stored(parcel_38, rack_44)", confidence: 0.95, age_s: 2400.0}
    - {fact: "stored(parcel_39, rack_16)", confidence: 0.95, age_s: 1800.0}
    - {fact: "stored(parcel_40, rack_43)", confidence: 0.95, age_s: 600.0}

movers:
  events:
    - {t_s: 0.0, object: parcel_01, from: rack_33, to: rack_24}
    - {t_s: 0.0, object: parcel_34, from: rack_34, to: rack_35}
    - {t_s: 0.0, object: parcel_05, from: rack_56, to: rack_11}
    - {t_s: 0.0, object: parcel_04, from: rack_54, to: rack_45}
    - {t_s: 0.0, object: parcel_20, from: rack_16, to: rack_13}
    - {t_s: 0.0, object: parcel_36, from: rack_51, to: rack_33}
    - {t_s: 120.0, object: parcel_03, from: rack_36, to: rack_46}
    - {t_s: 300.0, object: parcel_13, from: rack_16, to: rack_24}
    - {t_s: 480.0, object: parcel_16, from: rack_34, to: rack_32}
  # Other workers, about one parcel every five minutes, rack to rack.
  stochastic: {rate_per_s: 0.0033, places: [rack_11, rack_12, rack_13, rack_14, rack_15, rack_16, rack_21, rack_22, rack_23, rack_24, rack_25, rack_26, rack_31, rack_32, rack_33, rack_34, rack_35, rack_36, rack_41, rack_42, rack_43, rack_44, rack_45, rack_46, rack_51, rack_52, rack_53, rack_54, rack_55, rack_56]}

tasks:
  - stored(parcel_01, dock_1)
  - stored(parcel_34, dock_2)
  - stored(parcel_05, dock_3)
  - stored(parcel_04, dock_4)
  - stored(parcel_03, dock_1)
  - stored(parcel_13, dock_2)
  - stored(parcel_16, dock_3)
  - stored(parcel_02, dock_4)
  - stored(parcel_30, dock_1)
  - stored(parcel_11, dock_2)
  - stored(parcel_15, dock_3)
  - stored(parcel_19, dock_4)
  - stored(parcel_27, dock_1)
  - stored(parcel_07, dock_2)
  - stored(parcel_17, dock_3)

scheduling:
  safety_margin_s: 5.0
  max_detour_s: 20.0
  tick_s: 0.5
