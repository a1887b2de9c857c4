# drawn by `geoskill campaign --skill grasp --seed 11` (run 119); replay: run-controller --scenario grasp_s11_r0119.yaml
name: grasp_s11_r0119
description: 'campaign 11, run 119: grasp, demo start, 2 spheres'
skill: grasp
duration: 17.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 3, at: start}
  goal: {demo: 5, at: end}
obstacles:
- radius: 0.0336
  motion:
    type: wander
    center: [0.347194, -0.457078, 0.160273]
    extent: [0.12833, 0.062594, 0.113749]
    period_min: 1.549
    period_max: 4.647
    terms: 3
    seed: 531760743
- radius: 0.0531
  motion:
    type: linear
    start: [0.668698, -0.192814, 0.440045]
    end: [-0.020075, 0.059227, 0.379365]
    t_start: 1.119
    t_end: 8.324
