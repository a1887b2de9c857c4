# drawn by `geoskill campaign --skill grasp --seed 21` (run 116); replay: run-controller --scenario grasp_s21_r0116.yaml
name: grasp_s21_r0116
description: 'campaign 21, run 116: grasp, demo start, 1 spheres'
skill: grasp
duration: 12.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
obstacles:
- radius: 0.0373
  motion:
    type: circle
    center: [-0.023364, -0.180102, 0.523262]
    radius: 0.174
    period: 1.2583
    axis: [-0.594187, -0.270273, -0.757558]
    phase: 0.9063
