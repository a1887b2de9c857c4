# drawn by `geoskill campaign --skill pour --seed 52` (run 49); replay: run-controller --scenario pour_s52_r0049.yaml
name: pour_s52_r0049
description: 'campaign 52, run 49: pour, demo start, 3 spheres'
skill: pour
duration: 26.9
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 9, at: start}
  goal: {group: 1, at: end}
obstacles:
- radius: 0.0532
  motion:
    type: circle
    center: [0.400387, -0.317123, 0.261973]
    radius: 0.1535
    period: 7.7784
    axis: [-0.619787, -0.477191, 0.623019]
    phase: 1.8215
- radius: 0.0238
  motion:
    type: static
    position: [0.634462, 0.235258, 0.240282]
- radius: 0.0462
  motion:
    type: circle
    center: [0.100564, 0.227272, 0.272765]
    radius: 0.1904
    period: 1.5754
    axis: [-0.967167, -0.24748, -0.057803]
    phase: 0.4845
