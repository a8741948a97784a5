# Claim 5 (paper Fig. 13): UAV1's flight-path-angle subsystem under ASBC, DSBC and IDSBC.
# DSBC handles symmetric limits only, so, as in the paper, only the elevator channel is compared:
# `formation report` flies this file three times with controller.elevator_saturation = asbc,
# dsbc and idsbc (the thrust channel keeps the paper's IDSBC).  To make the elevator work near its
# limit, UAV1 starts 30 m below and 25 m behind its slot and the position law may ask for up to
# 8 m/s of relative speed: gamma_bar jumps to about 0.18 rad at
# t = 0, the step the three schemes answer.
name: saturation_comparison
description: UAV1 alone, a steep climb to its slot; compare e_gamma1 and delta_e across saturation schemes.
duration_s: 30.0
leader:
  initial_position_m: [10.0, 0.0]
  velocity_mps: [30.0, 0.0]
  sine_amplitude_mps: [0.0, 0.0]
followers:
  - {name: UAV1, position_m: [-15.0, -30.0], slot_m: [2.5, -5.0]}
controller:
  position: {max_relative_speed: 8.0}
  derived_bounds: false   # the claim needs the large command that the braking-derived cap would prevent
  elevator_saturation: idsbc
