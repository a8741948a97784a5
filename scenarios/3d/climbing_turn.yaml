name: climbing_turn
description: >-
  3-D: a climbing helix, 10 s straight, then 180 deg right on 400 m climbing 1.5 m/s at 30 m/s, then level;
  four followers stacked two over two.
duration_s: 70.0
origin_altitude_m: 300.0
leader:
  path:
    initial_position_m: [0.0, 0.0, 50.0]
    speed_mps: 30.0
    segments:
      - {kind: straight, duration_s: 10.0}
      - {kind: turn, radius_m: 400.0, angle_rad: 3.141592653589793, direction: right, climb_rate_mps: 1.5}
      - {kind: straight, duration_s: 10.0}
followers:
  - {name: top_left, position_m: [-24.0, 7.0, 60.0], slot_m: [-10.0, 6.0, 8.0]}
  - {name: top_right, position_m: [-25.0, -8.0, 57.0], slot_m: [-10.0, -6.0, 8.0]}
  - {name: low_left, position_m: [-26.0, 5.0, 46.0], slot_m: [-10.0, 6.0, -8.0]}
  - {name: low_right, position_m: [-23.0, -7.0, 41.0], slot_m: [-10.0, -6.0, -8.0]}
assignment: capt
