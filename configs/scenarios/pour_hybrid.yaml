# Hybrid pouring (paper Fig. 6), no obstacles: from the start beside can 2 to the pour over cup 0,
# a pair never demonstrated. The geodesic stitches the demonstration groups together: it follows
# group 2 to its can and up, runs along group 1's transport (within 2 mm of its data, 12% of the
# way within 3 cm) and comes down group 0's way to cup 0.
name: pour_hybrid
description: the learned pour from can 2 to cup 0 through group 1's data, no obstacles
skill: pour
duration: 20.0
safety_margin: 0.03
path:
  type: geodesic
  start: {group: 2, at: start}
  goal: {group: 0, at: end}
