# drawn by `geoskill campaign --skill grasp --seed 71` (run 241); replay: run-controller --scenario grasp_s71_r0241.yaml
name: grasp_s71_r0241
description: 'campaign 71, run 241: grasp, demo start, 2 spheres'
skill: grasp
duration: 16.9
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 6, at: start}
  goal: {demo: 6, at: end}
obstacles:
- radius: 0.0567
  motion:
    type: oscillate
    center: [0.538348, -0.170395, 0.285327]
    amplitude: [-0.04069, -0.007442, 0.036857]
    period: 0.4974
    phase: 4.1108
- radius: 0.0398
  motion:
    type: linear
    start: [-0.296833, 0.044777, 0.377557]
    end: [0.440576, -0.015295, 0.110938]
    t_start: 5.35
    t_end: 7.259
