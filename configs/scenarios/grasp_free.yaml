# The grasp skill with nothing in the way: the geodesic from demonstration 0's start to the grasp
# pose, planned on the shipped model and tracked by the safety-filtered controller.
name: grasp_free
description: the learned grasp from demo 0's start, no obstacles
skill: grasp
duration: 6.0
safety_margin: 0.03
path:
  type: geodesic
  start: {demo: 0, at: start}
  goal: {demo: 0, at: end}
