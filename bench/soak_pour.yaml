# The soak run of bench/soak.py (not a shipped scenario: 10 minutes): the pour skill from can 0
# to cup 0 and back, again and again, while three spheres wander (smooth pseudo-random drift)
# through boxes that cross the carry paths above the table. The planner re-plans while they move;
# the QP keeps every link outside the margin.
name: soak_pour
description: repeated pouring among three wandering spheres
skill: pour
duration: 600.0
safety_margin: 0.03
repeat: true
path:
  type: geodesic
  start: {group: 0, at: start}
  goal: {group: 0, at: end}
obstacles:
  - radius: 0.035
    motion: {type: wander, center: [0.57, -0.12, 0.28], extent: [0.07, 0.16, 0.06], period_min: 6.0, period_max: 18.0, seed: 1}
  - radius: 0.03
    motion: {type: wander, center: [0.30, 0.45, 0.25], extent: [0.06, 0.06, 0.10], period_min: 6.0, period_max: 18.0, seed: 2}
  - radius: 0.03
    motion: {type: wander, center: [0.62, 0.25, 0.22], extent: [0.06, 0.10, 0.08], period_min: 6.0, period_max: 18.0, seed: 3}
jitter: {time: 5.0, position: 0.01}
