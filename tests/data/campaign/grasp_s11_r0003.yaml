# drawn by `geoskill campaign --skill grasp --seed 11` (run 3); replay: run-controller --scenario grasp_s11_r0003.yaml
name: grasp_s11_r0003
description: 'campaign 11, run 3: grasp, demo start, 4 spheres'
skill: grasp
duration: 10.8
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 7, at: start}
  goal: {demo: 1, at: end}
obstacles:
- radius: 0.0201
  motion:
    type: oscillate
    center: [0.507118, 0.042881, 0.098679]
    amplitude: [-0.0817, 0.045319, -0.104872]
    period: 7.0293
    phase: 0.0717
- radius: 0.047
  motion:
    type: static
    position: [0.494676, -0.106432, 0.157445]
- radius: 0.0574
  motion:
    type: circle
    center: [0.688156, -0.331244, 0.722916]
    radius: 0.0502
    period: 0.3486
    axis: [0.363672, 0.136204, 0.921516]
    phase: 0.9857
- radius: 0.0439
  motion:
    type: linear
    start: [0.131528, -0.420577, 0.688705]
    end: [-0.079148, -0.052057, 0.344761]
    t_start: 2.667
    t_end: 6.404
