# drawn by `geoskill campaign --skill grasp --seed 81` (run 88); replay: run-controller --scenario grasp_s81_r0088.yaml
name: grasp_s81_r0088
description: 'campaign 81, run 88: grasp, demo start, 3 spheres'
skill: grasp
duration: 17.1
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 3, at: start}
  goal: {demo: 4, at: end}
obstacles:
- radius: 0.0529
  motion:
    type: oscillate
    center: [0.518093, -0.098393, 0.241163]
    amplitude: [0.109177, 0.132093, -0.006089]
    period: 1.1978
    phase: 0.4048
- radius: 0.0342
  motion:
    type: linear
    start: [-0.153086, 0.01849, 0.828013]
    end: [0.317705, -0.016781, 0.18954]
    t_start: 3.547
    t_end: 5.134
- radius: 0.0303
  motion:
    type: oscillate
    center: [0.543694, -0.045508, 0.114661]
    amplitude: [-0.088358, -0.027197, -0.014343]
    period: 1.6569
    phase: 3.7458
