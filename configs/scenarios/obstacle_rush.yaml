# A sphere driven fast (up to ~0.95 m/s) on a collision course with the hand while the arm
# reaches down to grasp. The planner cannot dodge it in time; the safety QP pushes the hand back
# (up to ~10 cm off its command, braking where the QP is infeasible) so every link stays outside
# the margin, and once the sphere has gone by the arm resumes and finishes the grasp.
name: obstacle_rush
description: a sphere rushes through where the hand is going; the QP dodges it, then the grasp goes on
skill: grasp
duration: 10.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
  inflate: 0.09
obstacles:
  - radius: 0.04
    motion: {type: linear, start: [0.60, 0.37, 0.16], end: [0.60, -0.63, 0.16], t_start: 1.5, t_end: 3.5}
jitter: {time: 0.2, position: 0.01}
