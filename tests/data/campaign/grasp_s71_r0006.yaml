# drawn by `geoskill campaign --skill grasp --seed 71` (run 6); replay: run-controller --scenario grasp_s71_r0006.yaml
name: grasp_s71_r0006
description: 'campaign 71, run 6: grasp, demo start, 3 spheres'
skill: grasp
duration: 15.7
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 1, at: start}
  goal: {demo: 7, at: end}
obstacles:
- radius: 0.0239
  motion:
    type: circle
    center: [0.488838, -0.227418, 0.366552]
    radius: 0.157
    period: 6.6716
    axis: [-0.648285, -0.571983, 0.502556]
    phase: 0.5846
- radius: 0.0449
  motion:
    type: linear
    start: [0.29429, 0.126512, 0.365756]
    end: [0.03491, -0.395027, 0.558075]
    t_start: 4.186
    t_end: 5.368
- radius: 0.0361
  motion:
    type: circle
    center: [0.173795, 0.052298, 0.370779]
    radius: 0.1737
    period: 3.6098
    axis: [0.270044, -0.525544, 0.806771]
    phase: 6.0122
