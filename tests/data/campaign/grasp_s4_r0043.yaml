# drawn by `geoskill campaign --skill grasp --seed 4` (run 43); replay: run-controller --scenario grasp_s4_r0043.yaml
name: grasp_s4_r0043
description: 'campaign 4, run 43: grasp, between start, 2 spheres'
skill: grasp
duration: 16.9
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.56029, -0.269196, 0.341187, 0.718294, -0.695536, 0.016321, 0.00419]
  goal: {demo: 1, at: end}
obstacles:
- radius: 0.0452
  motion:
    type: static
    position: [0.432353, -0.543247, 0.577305]
- radius: 0.0327
  motion:
    type: circle
    center: [0.474087, -0.099904, 0.175596]
    radius: 0.1254
    period: 3.61
    axis: [-0.246185, -0.396532, 0.884395]
    phase: 4.4575
