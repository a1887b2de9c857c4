# drawn by `geoskill campaign --skill grasp --seed 3` (run 7); replay: run-controller --scenario grasp_s3_r0007.yaml
name: grasp_s3_r0007
description: 'campaign 3, run 7: grasp, off start, 4 spheres'
skill: grasp
duration: 14.9
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.459878, -0.300425, 0.426989, 0.66413, -0.746315, 0.01665, -0.040855]
  goal: {demo: 7, at: end}
obstacles:
- radius: 0.0384
  motion:
    type: wander
    center: [0.51521, -0.080596, 0.10102]
    extent: [0.144866, 0.146682, 0.1129]
    period_min: 7.7313
    period_max: 23.194
    terms: 3
    seed: 192049253
- radius: 0.0271
  motion:
    type: static
    position: [0.487378, -0.175506, 0.347122]
- radius: 0.0282
  motion:
    type: circle
    center: [0.225946, -0.048319, 0.071826]
    radius: 0.1651
    period: 1.3612
    axis: [0.45597, 0.865618, -0.206872]
    phase: 0.447
- radius: 0.043
  motion:
    type: wander
    center: [0.199472, -0.472258, 0.47092]
    extent: [0.1395, 0.143589, 0.072321]
    period_min: 1.3349
    period_max: 4.0048
    terms: 3
    seed: 398126802
