# drawn by `geoskill campaign --skill pour --seed 52` (run 127); replay: run-controller --scenario pour_s52_r0127.yaml
name: pour_s52_r0127
description: 'campaign 52, run 127: pour, off start, 3 spheres'
skill: pour
duration: 27.9
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.443232, 0.030235, 0.154501, -0.523609, 0.480988, 0.493817, 0.500629]
  goal: {group: 1, at: end}
obstacles:
- radius: 0.0219
  motion:
    type: circle
    center: [0.310956, 0.107899, 0.132265]
    radius: 0.1907
    period: 2.5724
    axis: [-0.260006, 0.329331, -0.90771]
    phase: 4.4968
- radius: 0.0214
  motion:
    type: circle
    center: [0.277601, 0.169067, 0.354773]
    radius: 0.1603
    period: 1.5813
    axis: [-0.861088, -0.471647, 0.189939]
    phase: 1.2657
- radius: 0.026
  motion:
    type: static
    position: [0.370464, -0.311208, 0.290436]
