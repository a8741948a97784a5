name: diamond_in_3d
description: >-
  3-D: the paper's diamond (Table 1) written with y = 0 and a straight level leader (no leader.path, no sine):
  the plan's longitudinal geometry is the x-z plane's, and Algorithm 1 (ray_scan) is allowed since every y is 0.
duration_s: 60.0
origin_altitude_m: 300.0
leader:
  initial_position_m: [10.0, 0.0, 0.0]
  velocity_mps: [30.0, 0.0]
  sine_amplitude_mps: [0.0, 0.0]
  sine_omega_rad_s: 0.0
followers:
  - {name: uav1, position_m: [-8.0, 0.0, -8.0], slot_m: [2.5, 0.0, -5.0]}
  - {name: uav2, position_m: [-10.0, 0.0, 4.0], slot_m: [2.5, 0.0, 5.0]}
  - {name: uav3, position_m: [-12.0, 0.0, 3.0], slot_m: [-2.5, 0.0, 0.0]}
  - {name: uav4, position_m: [-9.0, 0.0, 12.0], slot_m: [-2.5, 0.0, 10.0]}
assignment: ray_scan
graph:
  pinned: [1]
  edges: [[1, 2], [1, 3], [3, 4]]
