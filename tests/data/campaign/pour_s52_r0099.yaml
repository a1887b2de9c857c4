# drawn by `geoskill campaign --skill pour --seed 52` (run 99); replay: run-controller --scenario pour_s52_r0099.yaml
name: pour_s52_r0099
description: 'campaign 52, run 99: pour, between start, 1 spheres'
skill: pour
duration: 27.0
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.434724, 0.070313, 0.137309, -0.492234, 0.50485, 0.501058, 0.50177]
  goal: {group: 0, at: end}
obstacles:
- radius: 0.0284
  motion:
    type: circle
    center: [0.154378, 0.072054, 0.319433]
    radius: 0.0856
    period: 0.6208
    axis: [0.103744, 0.971729, -0.212086]
    phase: 3.8503
