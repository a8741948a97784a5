# The first example sweep (docs/campaigns.md): the paper's position law (23) against its backstepping baseline in light,
# moderate and severe turbulence, 50 seeds each, on JSBSim.  Both laws fly the same 50 turbulence fields
# (the field comes from the scenario seed), so the report's paired differences compare like with like.
name: turbulence_laws
description: paper_diamond in light, moderate and severe Dryden turbulence, the paper's law against backstepping.
base: ../scenarios/paper_diamond.yaml
plant: jsbsim
seeds: 50
grid:
  disturbances.wind.turbulence.level: [light, moderate, severe]
  controller.position_law: [paper, backstepping]
metrics: [conditions.shape_error_rms_m, conditions.error_rms_m]
