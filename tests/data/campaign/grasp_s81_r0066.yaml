# drawn by `geoskill campaign --skill grasp --seed 81` (run 66); replay: run-controller --scenario grasp_s81_r0066.yaml
name: grasp_s81_r0066
description: 'campaign 81, run 66: grasp, demo start, 2 spheres'
skill: grasp
duration: 14.7
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 4, at: start}
  goal: {demo: 4, at: end}
obstacles:
- radius: 0.045
  motion:
    type: circle
    center: [0.209173, -0.049708, 0.550777]
    radius: 0.1184
    period: 0.7846
    axis: [0.436869, 0.249916, 0.864111]
    phase: 6.1798
- radius: 0.0226
  motion:
    type: wander
    center: [0.312601, -0.242218, 0.549618]
    extent: [0.125534, 0.104241, 0.112716]
    period_min: 7.5322
    period_max: 22.5965
    terms: 3
    seed: 1791284264
