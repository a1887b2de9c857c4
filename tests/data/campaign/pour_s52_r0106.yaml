# drawn by `geoskill campaign --skill pour --seed 52` (run 106); replay: run-controller --scenario pour_s52_r0106.yaml
name: pour_s52_r0106
description: 'campaign 52, run 106: pour, demo start, 4 spheres'
skill: pour
duration: 30.4
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 10, at: start}
  goal: {group: 1, at: end}
obstacles:
- radius: 0.0435
  motion:
    type: wander
    center: [0.610168, 0.379544, 0.045095]
    extent: [0.134331, 0.126626, 0.105685]
    period_min: 0.9859
    period_max: 2.9576
    terms: 3
    seed: 1112852687
- radius: 0.0412
  motion:
    type: linear
    start: [0.085775, 0.26476, 0.757837]
    end: [0.324408, -0.098435, 0.278247]
    t_start: 10.342
    t_end: 11.572
- radius: 0.0414
  motion:
    type: linear
    start: [1.529547, 0.278956, 0.552613]
    end: [0.778217, 0.170148, 0.647026]
    t_start: 8.064
    t_end: 11.516
- radius: 0.0228
  motion:
    type: linear
    start: [-0.285952, 0.104584, 0.577233]
    end: [0.365759, -0.038477, 0.456867]
    t_start: 12.381
    t_end: 13.92
