# The default scenario: the grasp skill while a sphere slides in fast from the side (under the
# start pose) and stops beside and below the hand's path, before the hand gets there. The planner
# re-plans every 10 ms while the sphere moves, with its current position in the ambient metric
# (radius + inflate, hard keep-out): the geodesic bends away from it and the hand slows past it;
# the controller switches to each new path without a jump and the QP keeps every link clear.
name: grasp_moving_obstacle
description: the learned grasp while a sphere slides into place beside demo 0's path
skill: grasp
duration: 10.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
  inflate: 0.09
obstacles:
  - radius: 0.03
    motion: {type: linear, start: [0.32, -0.45, 0.13], end: [0.32, -0.14, 0.13], t_start: 0.1, t_end: 0.8}
jitter: {time: 0.15, position: 0.01}
