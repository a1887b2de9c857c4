# The grasp skill with a small sphere standing beside its path, inside and below it (towards the
# robot base): unplanned, the hand would pass within ~1 cm of it (under the 3 cm margin). The
# planner sees it as a sphere of radius + inflate (0.03 + 0.08 m, about the hand's half-width), so
# the geodesic bends out around it from the start (hard keep-out) and the arm keeps 4-5 cm clear
# without the QP having to act; the sphere is clear of the arm at the grasp pose.
name: grasp_static_obstacle
description: the learned grasp bending around a sphere that stands beside demo 0's path
skill: grasp
duration: 10.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
  inflate: 0.08
obstacles:
  - radius: 0.03
    motion: {type: static, position: [0.30, -0.12, 0.19]}
jitter: {position: 0.01}
