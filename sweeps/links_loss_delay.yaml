# The third example sweep (docs/campaigns.md): packet loss x delay on every link of the graph (Bernoulli loss),
# 10 seeds per cell, on JSBSim.  The loss realisations come from the scenario seed (docs/disturbances.md).
name: links_loss_delay
description: paper_diamond with lossy, late links, loss 0-50 % x delay 0-200 ms.
base: ../scenarios/paper_diamond.yaml
plant: jsbsim
seeds: 10
grid:
  disturbances.links.all_edges.loss.probability: [0.0, 0.2, 0.5]
  disturbances.links.all_edges.delay_s: [0.0, 0.05, 0.2]
metrics: [final_position_error_m, conditions.error_p95_m]
