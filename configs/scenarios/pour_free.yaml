# Multi-mode pouring (paper Fig. 6) with nothing in the way: from the start beside can i (the
# first demo of group i) to the pour pose over cup j (the last pose of group j's first demo).
# `run-controller --scenario pour_free --from-group I --to-group J` runs any of the 9 pairs.
name: pour_free
description: the learned pour from beside can 0 to the pour over cup 0, no obstacles
skill: pour
duration: 24.0
safety_margin: 0.03
path:
  type: geodesic
  start: {group: 0, at: start}
  goal: {group: 0, at: end}
