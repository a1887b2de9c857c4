# The grasp skill while a sphere comes in from the side and stops where the elbow (links 3-4)
# passes, far (over 0.4 m) from the TCP path, so the planner has nothing to avoid. Only the link
# distances in the safety QP keep it off: the elbow swings away through the arm's redundancy and
# stays at the margin while the TCP tracks the unchanged geodesic to the grasp pose.
name: elbow_obstacle
description: the learned grasp while a sphere threatens the elbow, not the TCP
skill: grasp
duration: 10.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
obstacles:
  - radius: 0.06
    motion: {type: linear, start: [0.22, -0.70, 0.57], end: [0.22, -0.27, 0.57], t_start: 0.5, t_end: 2.5}
jitter: {time: 0.2, position: 0.01}
