name: s_turn
description: >-
  3-D: an S-turn, 10 s straight, 90 deg left then 90 deg right on 350 m at 30 m/s (the bank reverses through
  one roll ramp), 10 s straight; three followers in echelon right.
duration_s: 60.0
origin_altitude_m: 300.0
leader:
  path:
    initial_position_m: [0.0, 0.0, 50.0]
    speed_mps: 30.0
    # the largest bank rate at which no slot asks more than half the airframe's along-track authority in a roll
    # ramp (pre-flight turn_acceleration; docs/three-d.md)
    limits: {max_bank_rate_rad_s: 0.0654}
    segments:
      - {kind: straight, duration_s: 10.0}
      - {kind: turn, radius_m: 350.0, angle_rad: 1.5707963267948966, direction: left}
      - {kind: turn, radius_m: 350.0, angle_rad: 1.5707963267948966, direction: right}
      - {kind: straight, duration_s: 10.0}
followers:
  - {name: echelon1, position_m: [-22.0, -9.0, 51.0], slot_m: [-8.0, -8.0, 0.0]}
  - {name: echelon2, position_m: [-30.0, -17.0, 48.0], slot_m: [-16.0, -16.0, 0.0]}
  - {name: echelon3, position_m: [-38.0, -25.0, 52.0], slot_m: [-24.0, -24.0, 0.0]}
assignment: capt
