# drawn by `geoskill campaign --skill grasp --seed 81` (run 133); replay: run-controller --scenario grasp_s81_r0133.yaml
name: grasp_s81_r0133
description: 'campaign 81, run 133: grasp, off start, 2 spheres'
skill: grasp
duration: 17.0
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.578973, -0.246342, 0.318913, 0.674924, -0.737847, -0.002314, -0.007385]
  goal: {demo: 6, at: end}
obstacles:
- radius: 0.0227
  motion:
    type: linear
    start: [0.504673, -0.202221, 0.749694]
    end: [0.040546, -0.092871, 0.30039]
    t_start: 5.652
    t_end: 7.703
- radius: 0.0525
  motion:
    type: circle
    center: [0.636617, -0.497377, 0.700061]
    radius: 0.1081
    period: 2.3661
    axis: [0.637064, -0.644082, -0.423448]
    phase: 1.1181
