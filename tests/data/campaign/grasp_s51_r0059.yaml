# drawn by `geoskill campaign --skill grasp --seed 51` (run 59); replay: run-controller --scenario grasp_s51_r0059.yaml
name: grasp_s51_r0059
description: 'campaign 51, run 59: grasp, demo start, 2 spheres'
skill: grasp
duration: 17.1
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 3, at: start}
  goal: {demo: 4, at: end}
obstacles:
- radius: 0.044
  motion:
    type: linear
    start: [0.185912, 0.530352, 0.530564]
    end: [0.101319, -0.007899, 0.403552]
    t_start: 4.234
    t_end: 5.766
- radius: 0.0555
  motion:
    type: oscillate
    center: [0.488938, -0.136132, 0.080368]
    amplitude: [0.009818, 0.016233, 0.047002]
    period: 0.4477
    phase: 0.375
