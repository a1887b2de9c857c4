# drawn by `geoskill campaign --skill grasp --seed 61` (run 232); replay: run-controller --scenario grasp_s61_r0232.yaml
name: grasp_s61_r0232
description: 'campaign 61, run 232: grasp, demo start, 3 spheres'
skill: grasp
duration: 16.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 2, at: start}
  goal: {demo: 2, at: end}
obstacles:
- radius: 0.0383
  motion:
    type: linear
    start: [0.991556, -0.707166, 0.628772]
    end: [0.480047, -0.469863, 0.460032]
    t_start: 6.509
    t_end: 7.745
- radius: 0.0206
  motion:
    type: oscillate
    center: [0.564218, -0.134227, 0.224783]
    amplitude: [0.025182, 0.043054, 0.010175]
    period: 0.3296
    phase: 1.2335
- radius: 0.0295
  motion:
    type: linear
    start: [0.120855, 0.265236, 0.506335]
    end: [0.052754, -0.382362, 0.16736]
    t_start: 3.796
    t_end: 8.506
