# drawn by `geoskill campaign --skill grasp --seed 51` (run 241); replay: run-controller --scenario grasp_s51_r0241.yaml
name: grasp_s51_r0241
description: 'campaign 51, run 241: grasp, demo start, 2 spheres'
skill: grasp
duration: 15.6
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 4, at: start}
  goal: {demo: 0, at: end}
obstacles:
- radius: 0.0385
  motion:
    type: linear
    start: [-0.282287, -0.19022, 0.78393]
    end: [0.205973, 0.014833, 0.549415]
    t_start: 5.725
    t_end: 7.487
- radius: 0.0399
  motion:
    type: linear
    start: [0.276304, 0.140621, 0.762498]
    end: [0.094275, 0.096187, 0.334689]
    t_start: 8.027
    t_end: 8.964
