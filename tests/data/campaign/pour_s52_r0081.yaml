# drawn by `geoskill campaign --skill pour --seed 52` (run 81); replay: run-controller --scenario pour_s52_r0081.yaml
name: pour_s52_r0081
description: 'campaign 52, run 81: pour, demo start, 2 spheres'
skill: pour
duration: 29.1
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 4, at: start}
  goal: {group: 0, at: end}
obstacles:
- radius: 0.0329
  motion:
    type: static
    position: [0.720148, -0.370778, 0.517942]
- radius: 0.0579
  motion:
    type: linear
    start: [-0.342253, 0.247017, 0.562978]
    end: [0.343428, -0.088568, 0.438488]
    t_start: 8.874
    t_end: 12.073
