# drawn by `geoskill campaign --skill grasp --seed 51` (run 261); replay: run-controller --scenario grasp_s51_r0261.yaml
name: grasp_s51_r0261
description: 'campaign 51, run 261: grasp, demo start, 2 spheres'
skill: grasp
duration: 10.7
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 7, at: start}
  goal: {demo: 0, at: end}
obstacles:
- radius: 0.0507
  motion:
    type: wander
    center: [0.479151, -0.127297, 0.155527]
    extent: [0.074469, 0.146447, 0.111424]
    period_min: 1.1861
    period_max: 3.5583
    terms: 3
    seed: 1677149773
- radius: 0.0483
  motion:
    type: circle
    center: [0.038034, -0.191565, 0.43642]
    radius: 0.1193
    period: 1.0921
    axis: [0.924003, -0.179517, 0.337626]
    phase: 1.7136
