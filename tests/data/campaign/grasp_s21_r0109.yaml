# drawn by `geoskill campaign --skill grasp --seed 21` (run 109); replay: run-controller --scenario grasp_s21_r0109.yaml
name: grasp_s21_r0109
description: 'campaign 21, run 109: grasp, demo start, 4 spheres'
skill: grasp
duration: 16.1
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 6, at: start}
  goal: {demo: 2, at: end}
obstacles:
- radius: 0.0355
  motion:
    type: linear
    start: [0.642711, -0.774626, 0.556318]
    end: [0.495014, -0.382768, 0.582993]
    t_start: 0.063
    t_end: 9.895
- radius: 0.0445
  motion:
    type: linear
    start: [0.208949, 0.209141, 0.364562]
    end: [-0.084465, -0.455546, 0.277383]
    t_start: 0.493
    t_end: 2.038
- radius: 0.0498
  motion:
    type: circle
    center: [0.524376, -0.121674, 0.179059]
    radius: 0.0671
    period: 0.4425
    axis: [0.531562, 0.830801, -0.164959]
    phase: 1.8823
- radius: 0.0328
  motion:
    type: wander
    center: [0.414436, -0.313869, 0.362242]
    extent: [0.110025, 0.097217, 0.130163]
    period_min: 8.5909
    period_max: 25.7728
    terms: 3
    seed: 1868598165
