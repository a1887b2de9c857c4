# drawn by `geoskill campaign --skill grasp --seed 21` (run 257); replay: run-controller --scenario grasp_s21_r0257.yaml
name: grasp_s21_r0257
description: 'campaign 21, run 257: grasp, demo start, 4 spheres'
skill: grasp
duration: 12.5
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 5, at: end}
obstacles:
- radius: 0.0512
  motion:
    type: static
    position: [0.399941, -0.177381, 0.305876]
- radius: 0.027
  motion:
    type: circle
    center: [0.509771, 0.007605, 0.120333]
    radius: 0.1384
    period: 1.0361
    axis: [-0.251469, -0.897667, -0.36188]
    phase: 4.6775
- radius: 0.021
  motion:
    type: linear
    start: [0.197225, -0.366248, 0.85725]
    end: [0.215692, -0.209502, 0.376334]
    t_start: 0.063
    t_end: 5.436
- radius: 0.0275
  motion:
    type: linear
    start: [0.579798, -0.067887, 0.047782]
    end: [0.056535, -0.307137, 0.45676]
    t_start: 0.247
    t_end: 6.588
