# drawn by `geoskill campaign --skill grasp --seed 71` (run 299); replay: run-controller --scenario grasp_s71_r0299.yaml
name: grasp_s71_r0299
description: 'campaign 71, run 299: grasp, demo start, 4 spheres'
skill: grasp
duration: 10.7
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 7, at: start}
  goal: {demo: 2, at: end}
obstacles:
- radius: 0.0294
  motion:
    type: oscillate
    center: [0.448165, -0.115168, 0.284331]
    amplitude: [0.042674, -0.078421, 0.027523]
    period: 0.9297
    phase: 4.1789
- radius: 0.0332
  motion:
    type: oscillate
    center: [0.539147, -0.171166, 0.21132]
    amplitude: [0.139422, 0.088396, -0.100524]
    period: 2.2792
    phase: 2.7408
- radius: 0.0338
  motion:
    type: circle
    center: [0.485454, -0.212931, 0.192617]
    radius: 0.1447
    period: 1.8167
    axis: [0.486806, 0.006461, -0.873486]
    phase: 4.4598
- radius: 0.051
  motion:
    type: circle
    center: [0.126628, 0.077276, 0.490663]
    radius: 0.0993
    period: 1.1585
    axis: [-0.272212, 0.277143, -0.921462]
    phase: 3.3318
