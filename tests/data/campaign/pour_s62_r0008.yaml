# drawn by `geoskill campaign --skill pour --seed 62` (run 8); replay: run-controller --scenario pour_s62_r0008.yaml
name: pour_s62_r0008
description: 'campaign 62, run 8: pour, demo start, 4 spheres'
skill: pour
duration: 27.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 11, at: start}
  goal: {group: 2, at: end}
obstacles:
- radius: 0.0553
  motion:
    type: oscillate
    center: [0.582584, 0.404552, 0.137486]
    amplitude: [-0.022412, -0.084154, 0.109064]
    period: 1.6147
    phase: 0.4322
- radius: 0.0353
  motion:
    type: wander
    center: [0.202235, 0.042155, 0.305779]
    extent: [0.147343, 0.104178, 0.082813]
    period_min: 1.669
    period_max: 5.007
    terms: 3
    seed: 1185317630
- radius: 0.0396
  motion:
    type: wander
    center: [0.252917, -0.264076, 0.253511]
    extent: [0.127012, 0.109192, 0.074027]
    period_min: 0.8425
    period_max: 2.5276
    terms: 3
    seed: 1544315351
- radius: 0.0235
  motion:
    type: oscillate
    center: [0.285522, -0.150867, 0.277785]
    amplitude: [0.063347, 0.170874, -0.036018]
    period: 2.8805
    phase: 0.1511
