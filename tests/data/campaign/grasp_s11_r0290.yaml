# drawn by `geoskill campaign --skill grasp --seed 11` (run 290); replay: run-controller --scenario grasp_s11_r0290.yaml
name: grasp_s11_r0290
description: 'campaign 11, run 290: grasp, demo start, 1 spheres'
skill: grasp
duration: 16.7
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 3, at: start}
  goal: {demo: 2, at: end}
obstacles:
- radius: 0.053
  motion:
    type: oscillate
    center: [0.44206, -0.082973, 0.235462]
    amplitude: [-0.02955, 0.040202, 0.155045]
    period: 7.6055
    phase: 0.4339
