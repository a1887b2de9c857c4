# drawn by `geoskill campaign --skill grasp --seed 1` (run 1); replay: run-controller --scenario grasp_s1_r0001.yaml
name: grasp_s1_r0001
description: 'campaign 1, run 1: grasp, demo start, 4 spheres'
skill: grasp
duration: 17.9
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 3, at: start}
  goal: {demo: 7, at: end}
obstacles:
- radius: 0.0381
  motion:
    type: oscillate
    center: [0.432264, -0.524706, 0.563271]
    amplitude: [0.048482, -0.110924, 0.032818]
    period: 1.07
    phase: 3.1013
- radius: 0.0272
  motion:
    type: linear
    start: [0.722499, -0.209804, 0.0]
    end: [0.42048, -0.038689, 0.291806]
    t_start: 5.493
    t_end: 6.542
- radius: 0.0371
  motion:
    type: static
    position: [0.775937, -0.181425, 0.447502]
- radius: 0.0474
  motion:
    type: oscillate
    center: [0.478642, -0.151599, 0.220645]
    amplitude: [0.027952, -0.030428, 0.176122]
    period: 2.0533
    phase: 3.932
