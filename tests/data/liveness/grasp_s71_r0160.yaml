# drawn by `geoskill campaign --skill grasp --seed 71` (run 160); replay: run-controller --scenario grasp_s71_r0160.yaml
name: grasp_s71_r0160
description: 'campaign 71, run 160: grasp, off start, 2 spheres'
skill: grasp
duration: 17.3
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.524914, -0.298114, 0.363446, 0.750985, -0.659519, 0.032489, 0.000937]
  goal: {demo: 3, at: end}
obstacles:
- radius: 0.0265
  motion:
    type: circle
    center: [0.527441, 0.080374, 0.085251]
    radius: 0.1699
    period: 6.1992
    axis: [0.903497, -0.181712, -0.388168]
    phase: 3.1917
- radius: 0.0577
  motion:
    type: oscillate
    center: [0.552275, 0.519688, 0.3692]
    amplitude: [0.062893, 0.021845, -0.024101]
    period: 0.5338
    phase: 2.7526
