# drawn by `geoskill campaign --skill pour --seed 62` (run 9); replay: run-controller --scenario pour_s62_r0009.yaml
name: pour_s62_r0009
description: 'campaign 62, run 9: pour, between start, 2 spheres'
skill: pour
duration: 26.4
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.439526, 0.050671, 0.156733, -0.49352, 0.507011, 0.495994, 0.503357]
  goal: {group: 0, at: end}
obstacles:
- radius: 0.0529
  motion:
    type: linear
    start: [0.612792, 0.141218, 0.54818]
    end: [0.22703, -0.15361, 0.178332]
    t_start: 0.06
    t_end: 16.667
- radius: 0.0428
  motion:
    type: circle
    center: [0.105468, 0.04621, 0.466962]
    radius: 0.1303
    period: 1.2754
    axis: [0.586386, -0.656626, 0.474335]
    phase: 5.2746
