name: waypoint_rectangle
description: >-
  3-D: a leader flies a rectangle of waypoints (800 m x 500 m, fillets of radius 200 m at 30 m/s, four
  left corners of 90 deg) back to its start; four followers in a box (two levels, 10 m apart).
duration_s: 120.0
origin_altitude_m: 300.0
leader:
  path:
    initial_position_m: [0.0, 0.0, 50.0]
    speed_mps: 30.0
    # the largest bank rate at which no slot asks more than half the airframe's along-track authority in a roll
    # ramp (pre-flight turn_acceleration; docs/three-d.md)
    limits: {max_bank_rate_rad_s: 0.2017}
    segments:
      - kind: waypoints
        radius_m: 200.0
        waypoints_m: [[800.0, 0.0], [800.0, 500.0], [0.0, 500.0], [0.0, 0.0], [400.0, 0.0]]
followers:
  - {name: box1, position_m: [-24.0, 9.0, 53.0], slot_m: [-10.0, 8.0, 5.0]}
  - {name: box2, position_m: [-26.0, -10.0, 56.0], slot_m: [-10.0, -8.0, 5.0]}
  - {name: box3, position_m: [-25.0, 7.0, 43.0], slot_m: [-10.0, 8.0, -5.0]}
  - {name: box4, position_m: [-23.0, -9.0, 44.0], slot_m: [-10.0, -8.0, -5.0]}
assignment: capt
