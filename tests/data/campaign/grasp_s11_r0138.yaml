# drawn by `geoskill campaign --skill grasp --seed 11` (run 138); replay: run-controller --scenario grasp_s11_r0138.yaml
name: grasp_s11_r0138
description: 'campaign 11, run 138: grasp, demo start, 3 spheres'
skill: grasp
duration: 11.1
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 7, at: start}
  goal: {demo: 3, at: end}
obstacles:
- radius: 0.0584
  motion:
    type: linear
    start: [0.412729, 0.433944, 0.070705]
    end: [-0.068109, -0.046518, 0.267269]
    t_start: 3.971
    t_end: 5.359
- radius: 0.0517
  motion:
    type: static
    position: [0.796914, 0.286752, 0.747078]
- radius: 0.0266
  motion:
    type: static
    position: [0.68817, -0.080032, 0.343576]
