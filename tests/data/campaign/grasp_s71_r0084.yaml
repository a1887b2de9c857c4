# drawn by `geoskill campaign --skill grasp --seed 71` (run 84); replay: run-controller --scenario grasp_s71_r0084.yaml
name: grasp_s71_r0084
description: 'campaign 71, run 84: grasp, off start, 4 spheres'
skill: grasp
duration: 18.8
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.522076, -0.29836, 0.369433, 0.721242, -0.687746, 0.022549, -0.079417]
  goal: {demo: 4, at: end}
obstacles:
- radius: 0.0344
  motion:
    type: wander
    center: [0.499292, 0.007327, 0.017825]
    extent: [0.113044, 0.055694, 0.110358]
    period_min: 0.8488
    period_max: 2.5464
    terms: 3
    seed: 1111838487
- radius: 0.0253
  motion:
    type: oscillate
    center: [0.579871, -0.540395, 0.137776]
    amplitude: [-0.024815, -0.065519, 0.093945]
    period: 0.9221
    phase: 4.4169
- radius: 0.0348
  motion:
    type: linear
    start: [0.322754, 0.020915, 0.255068]
    end: [-0.208004, -0.088954, 0.734307]
    t_start: 5.261
    t_end: 7.156
- radius: 0.0514
  motion:
    type: circle
    center: [0.486002, -0.460443, 0.50622]
    radius: 0.1652
    period: 1.4167
    axis: [-0.131374, -0.348694, -0.927984]
    phase: 5.7758
