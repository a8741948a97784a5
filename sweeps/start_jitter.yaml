# The second example sweep (docs/campaigns.md): Table 1's starts moved by up to 3 m along each axis and the start
# airspeeds drawn around 30 m/s, 100 seeds, on JSBSim.  Each seed's draws come from its own stream (docs/campaigns.md).
name: start_jitter
description: paper_diamond from jittered starts (+-3 m per axis, airspeed 30 +- 1 m/s inside 28-32 m/s).
base: ../scenarios/paper_diamond.yaml
plant: jsbsim
seeds: 100
random:
  - {field: "followers[*].position_m", uniform: [-3.0, 3.0], add: true}
  - {field: "followers[*].airspeed_mps", normal: [30.0, 1.0], range: [28.0, 32.0]}
metrics: [final_position_error_m]
