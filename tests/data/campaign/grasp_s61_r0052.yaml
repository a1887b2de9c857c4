# drawn by `geoskill campaign --skill grasp --seed 61` (run 52); replay: run-controller --scenario grasp_s61_r0052.yaml
name: grasp_s61_r0052
description: 'campaign 61, run 52: grasp, demo start, 4 spheres'
skill: grasp
duration: 16.7
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 3, at: start}
  goal: {demo: 2, at: end}
obstacles:
- radius: 0.0558
  motion:
    type: circle
    center: [-0.004207, 0.038054, 0.746991]
    radius: 0.1865
    period: 1.5473
    axis: [-0.900207, -0.278982, -0.33436]
    phase: 2.3993
- radius: 0.0549
  motion:
    type: linear
    start: [0.644172, 0.187711, 0.015964]
    end: [0.355552, -0.142476, 0.301468]
    t_start: 1.236
    t_end: 4.375
- radius: 0.0462
  motion:
    type: linear
    start: [0.750752, -0.190099, 0.550251]
    end: [0.049188, -0.000559, 0.291927]
    t_start: 4.413
    t_end: 6.168
- radius: 0.047
  motion:
    type: oscillate
    center: [0.451059, -0.081705, 0.166923]
    amplitude: [0.041008, 0.023342, -0.021694]
    period: 0.3793
    phase: 5.6064
