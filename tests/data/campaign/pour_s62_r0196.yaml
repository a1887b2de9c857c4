# drawn by `geoskill campaign --skill pour --seed 62` (run 196); replay: run-controller --scenario pour_s62_r0196.yaml
name: pour_s62_r0196
description: 'campaign 62, run 196: pour, between start, 4 spheres'
skill: pour
duration: 28.2
safety_margin: 0.03
path:
  type: geodesic
  start:
    pose: [0.681202, 0.250773, 0.137178, -0.500919, 0.499908, 0.504833, 0.494283]
  goal: {group: 1, at: end}
obstacles:
- radius: 0.0229
  motion:
    type: linear
    start: [0.582397, -0.250875, 0.156289]
    end: [0.167103, 0.309602, 0.137593]
    t_start: 7.852
    t_end: 9.937
- radius: 0.0571
  motion:
    type: static
    position: [0.491147, -0.149737, 0.290198]
- radius: 0.041
  motion:
    type: circle
    center: [0.585595, 0.241922, 0.132155]
    radius: 0.1764
    period: 1.1126
    axis: [0.263099, 0.840417, 0.473792]
    phase: 0.3223
- radius: 0.032
  motion:
    type: circle
    center: [0.151107, -0.03976, 0.295728]
    radius: 0.0961
    period: 2.2965
    axis: [-0.047578, 0.94426, 0.325745]
    phase: 5.5273
