# drawn by `geoskill campaign --skill grasp --seed 71` (run 158); replay: run-controller --scenario grasp_s71_r0158.yaml
name: grasp_s71_r0158
description: 'campaign 71, run 158: grasp, demo start, 4 spheres'
skill: grasp
duration: 16.6
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 6, at: start}
  goal: {demo: 0, at: end}
obstacles:
- radius: 0.0426
  motion:
    type: circle
    center: [0.105095, -0.139417, 0.289236]
    radius: 0.0863
    period: 0.9685
    axis: [0.943474, -0.073242, 0.323252]
    phase: 2.2599
- radius: 0.0415
  motion:
    type: linear
    start: [0.585925, 0.380693, 0.166384]
    end: [0.939064, 0.659881, 0.635505]
    t_start: 3.621
    t_end: 6.948
- radius: 0.0307
  motion:
    type: oscillate
    center: [0.415361, -0.324593, 0.534744]
    amplitude: [0.004472, 0.094015, -0.089812]
    period: 1.0817
    phase: 1.3134
- radius: 0.0579
  motion:
    type: oscillate
    center: [0.567211, -0.074394, 0.690736]
    amplitude: [0.049407, -0.109015, 0.084283]
    period: 6.9787
    phase: 1.0721
