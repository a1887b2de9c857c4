# The grasp skill with a sphere standing on its path: the geodesic bends around it through the
# obstacle's ambient metric (the graph is cut around it), the QP keeps the links clear.
name: grasp_static_obstacle
description: the learned grasp around a sphere that stands on demo 0's path
skill: grasp
duration: 10.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
obstacles:
  - radius: 0.04
    motion: {type: static, position: [0.42, -0.12, 0.23]}
jitter: {position: 0.01}
