# drawn by `geoskill campaign --skill grasp --seed 1` (run 15); replay: run-controller --scenario grasp_s1_r0015.yaml
name: grasp_s1_r0015
description: 'campaign 1, run 15: grasp, demo start, 3 spheres'
skill: grasp
duration: 10.7
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 7, at: start}
  goal: {demo: 0, at: end}
obstacles:
- radius: 0.0488
  motion:
    type: circle
    center: [0.655486, 0.272227, 0.546479]
    radius: 0.196
    period: 2.2426
    axis: [0.348198, 0.004375, 0.937411]
    phase: 5.2957
- radius: 0.0281
  motion:
    type: linear
    start: [0.426359, -0.313165, 0.051396]
    end: [0.500902, -0.044225, 0.405627]
    t_start: 2.147
    t_end: 3.235
- radius: 0.0239
  motion:
    type: circle
    center: [0.548427, -0.110352, 0.139265]
    radius: 0.1526
    period: 1.3719
    axis: [-0.039347, 0.96623, 0.254658]
    phase: 3.0373
