# drawn by `geoskill campaign --skill grasp --seed 1` (run 6); replay: run-controller --scenario grasp_s1_r0006.yaml
name: grasp_s1_r0006
description: 'campaign 1, run 6: grasp, demo start, 3 spheres'
skill: grasp
duration: 14.9
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 1, at: start}
  goal: {demo: 2, at: end}
obstacles:
- radius: 0.0358
  motion:
    type: linear
    start: [0.293418, -0.558482, 1.14416]
    end: [0.454874, -0.497086, 0.501292]
    t_start: 1.36
    t_end: 4.322
- radius: 0.0522
  motion:
    type: wander
    center: [0.164775, 0.216315, 0.480431]
    extent: [0.131913, 0.116302, 0.136754]
    period_min: 1.4919
    period_max: 4.4757
    terms: 3
    seed: 592942190
- radius: 0.0584
  motion:
    type: circle
    center: [0.496581, -0.148199, 0.224384]
    radius: 0.1623
    period: 1.427
    axis: [-0.37542, -0.887688, -0.266589]
    phase: 1.0839
