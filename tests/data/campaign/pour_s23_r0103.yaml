# drawn by `geoskill campaign --skill pour --seed 23` (run 103); replay: run-controller --scenario pour_s23_r0103.yaml
name: pour_s23_r0103
description: 'campaign 23, run 103: pour, demo start, 4 spheres'
skill: pour
duration: 32.3
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 6, at: start}
  goal: {group: 1, at: end}
obstacles:
- radius: 0.0588
  motion:
    type: oscillate
    center: [0.797879, 0.500255, 0.473111]
    amplitude: [0.032749, 0.008216, -0.049817]
    period: 0.7073
    phase: 4.9376
- radius: 0.043
  motion:
    type: linear
    start: [0.468733, 0.17451, 0.396457]
    end: [-0.081736, -0.268377, 0.410883]
    t_start: 13.61
    t_end: 15.936
- radius: 0.0469
  motion:
    type: linear
    start: [-0.157843, 0.050583, 0.234841]
    end: [0.269885, 0.039873, 0.417167]
    t_start: 17.089
    t_end: 18.327
- radius: 0.051
  motion:
    type: wander
    center: [0.525599, 0.287862, 0.40852]
    extent: [0.077067, 0.085455, 0.116584]
    period_min: 2.8692
    period_max: 8.6076
    terms: 3
    seed: 1307656614
