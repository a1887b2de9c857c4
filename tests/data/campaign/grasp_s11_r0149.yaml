# drawn by `geoskill campaign --skill grasp --seed 11` (run 149); replay: run-controller --scenario grasp_s11_r0149.yaml
name: grasp_s11_r0149
description: 'campaign 11, run 149: grasp, off start, 2 spheres'
skill: grasp
duration: 18.0
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.563519, -0.261231, 0.354436, 0.712182, -0.696273, 0.079234, 0.041508]
  goal: {demo: 0, at: end}
obstacles:
- radius: 0.0475
  motion:
    type: linear
    start: [0.9586, 0.309099, 0.422816]
    end: [0.514036, -0.091254, 0.300546]
    t_start: 0.041
    t_end: 9.12
- radius: 0.0571
  motion:
    type: linear
    start: [0.336905, -0.268824, 0.290328]
    end: [0.774084, -0.010336, 0.195713]
    t_start: 0.023
    t_end: 13.569
