# Pouring with moving obstacles (paper Fig. 7): from the start beside can 0 to the pour over cup 0
# while two spheres cross the motion's path ahead of the hand: one sweeps out from beside the
# robot over the can while the hand is down at it, the other rises diagonally through the
# transport towards the cup while the hand lifts the can. The geodesic is re-planned every 10 ms
# while they move (the hand holds back at the can until the first has passed) and returns to the
# demonstrated way once they are gone.
name: pour_dynamic
description: the learned pour (can 0 to cup 0) while two spheres cross its path
skill: pour
duration: 20.0
safety_margin: 0.03
path:
  type: geodesic
  start: {group: 0, at: start}
  goal: {group: 0, at: end}
  inflate: 0.09
obstacles:
  - radius: 0.04
    motion: {type: linear, start: [-0.05, 0.24, 0.30], end: [0.75, 0.24, 0.30], t_start: 2.5, t_end: 4.5}
  - radius: 0.04
    motion: {type: linear, start: [0.25, -0.25, 0.02], end: [0.74, -0.25, 0.51], t_start: 6.0, t_end: 8.0}
jitter: {time: 0.3, position: 0.01}
