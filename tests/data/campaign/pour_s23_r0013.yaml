# drawn by `geoskill campaign --skill pour --seed 23` (run 13); replay: run-controller --scenario pour_s23_r0013.yaml
name: pour_s23_r0013
description: 'campaign 23, run 13: pour, between start, 4 spheres'
skill: pour
duration: 32.8
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.55674, 0.147564, 0.156721, -0.491904, 0.501368, 0.5014, 0.505231]
  goal: {group: 1, at: end}
obstacles:
- radius: 0.0593
  motion:
    type: oscillate
    center: [0.44263, 0.239928, 0.217031]
    amplitude: [-0.070491, 0.155937, -0.045942]
    period: 9.1223
    phase: 0.1859
- radius: 0.0492
  motion:
    type: static
    position: [0.202013, 0.539636, 0.331443]
- radius: 0.0513
  motion:
    type: wander
    center: [0.332566, -0.258758, 0.205542]
    extent: [0.087539, 0.135252, 0.140084]
    period_min: 1.427
    period_max: 4.281
    terms: 3
    seed: 1334280760
- radius: 0.0253
  motion:
    type: circle
    center: [0.41419, -0.162654, 0.298036]
    radius: 0.1674
    period: 1.1303
    axis: [-0.426512, -0.9044, 0.01221]
    phase: 3.8955
