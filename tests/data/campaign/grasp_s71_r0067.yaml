# drawn by `geoskill campaign --skill grasp --seed 71` (run 67); replay: run-controller --scenario grasp_s71_r0067.yaml
name: grasp_s71_r0067
description: 'campaign 71, run 67: grasp, demo start, 3 spheres'
skill: grasp
duration: 11.1
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 4, at: end}
obstacles:
- radius: 0.0224
  motion:
    type: circle
    center: [0.34869, -0.171109, 0.251641]
    radius: 0.1044
    period: 2.5992
    axis: [0.243743, 0.561297, -0.790908]
    phase: 3.2299
- radius: 0.0292
  motion:
    type: wander
    center: [0.342142, -0.143701, 0.33236]
    extent: [0.13051, 0.068896, 0.115295]
    period_min: 1.6748
    period_max: 5.0245
    terms: 3
    seed: 1695156077
- radius: 0.0267
  motion:
    type: circle
    center: [0.036473, -0.006976, 0.506382]
    radius: 0.1786
    period: 16.1792
    axis: [0.920679, -0.256239, -0.294434]
    phase: 5.0306
