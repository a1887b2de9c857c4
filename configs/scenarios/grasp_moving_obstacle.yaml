# The default scenario: the grasp skill while a sphere drops through its path ahead of the hand. The planner re-plans
# every 10 ms while the sphere moves, with the sphere's current position in the ambient metric;
# the controller switches to each new path without a jump and the QP keeps every link clear.
name: grasp_moving_obstacle
description: the learned grasp while a sphere drops through demo 0's path
skill: grasp
duration: 8.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
obstacles:
  - radius: 0.05
    motion: {type: linear, start: [0.42, -0.15, 0.60], end: [0.42, -0.15, -0.05], t_start: 0.3, t_end: 3.3}
jitter: {time: 0.3, position: 0.01}
