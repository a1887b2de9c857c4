# drawn by `geoskill campaign --skill grasp --seed 11` (run 99); replay: run-controller --scenario grasp_s11_r0099.yaml
name: grasp_s11_r0099
description: 'campaign 11, run 99: grasp, demo start, 1 spheres'
skill: grasp
duration: 11.3
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 7, at: start}
  goal: {demo: 7, at: end}
obstacles:
- radius: 0.0295
  motion:
    type: linear
    start: [-0.234653, 0.172404, 0.290958]
    end: [0.181192, -0.006748, 0.473189]
    t_start: 0.081
    t_end: 18.292
