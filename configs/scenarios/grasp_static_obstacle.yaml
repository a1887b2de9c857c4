# The grasp skill with a sphere standing beside its path (its centre 8 cm from demo 0's): the
# geodesic bends around it (the obstacle's ambient metric, the graph cut around it), the QP keeps
# the links clear.
name: grasp_static_obstacle
description: the learned grasp around a sphere that stands beside demo 0's path
skill: grasp
duration: 12.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
  inflate: 0.06
obstacles:
  - radius: 0.04
    motion: {type: static, position: [0.425, -0.145, 0.151]}
jitter: {position: 0.01}
