# drawn by `geoskill campaign --skill grasp --seed 61` (run 34); replay: run-controller --scenario grasp_s61_r0034.yaml
name: grasp_s61_r0034
description: 'campaign 61, run 34: grasp, demo start, 1 spheres'
skill: grasp
duration: 14.8
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 4, at: start}
  goal: {demo: 1, at: end}
obstacles:
- radius: 0.0332
  motion:
    type: oscillate
    center: [0.240743, 0.012645, 0.517613]
    amplitude: [-0.172437, 0.020599, -0.098624]
    period: 1.3768
    phase: 3.3579
