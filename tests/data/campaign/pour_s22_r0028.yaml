# drawn by `geoskill campaign --skill pour --seed 22` (run 28); replay: run-controller --scenario pour_s22_r0028.yaml
name: pour_s22_r0028
description: 'campaign 22, run 28: pour, between start, 4 spheres'
skill: pour
duration: 27.0
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.429408, 0.064869, 0.146422, -0.496784, 0.500381, 0.500156, 0.502662]
  goal: {group: 1, at: end}
obstacles:
- radius: 0.031
  motion:
    type: oscillate
    center: [0.086486, -0.144666, 0.438231]
    amplitude: [0.00253, 0.137612, -0.026436]
    period: 2.3725
    phase: 3.9488
- radius: 0.0287
  motion:
    type: wander
    center: [0.667765, -0.367928, 0.572325]
    extent: [0.050021, 0.083444, 0.114267]
    period_min: 1.712
    period_max: 5.1361
    terms: 3
    seed: 284367683
- radius: 0.0388
  motion:
    type: oscillate
    center: [0.100802, -0.172261, 0.467954]
    amplitude: [-0.047721, -0.033221, -0.004109]
    period: 0.4163
    phase: 3.2678
- radius: 0.0264
  motion:
    type: linear
    start: [0.743672, -0.148356, 0.442813]
    end: [0.017655, -0.317229, 0.218675]
    t_start: 11.875
    t_end: 14.363
