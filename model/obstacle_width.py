"""How wide an obstacle's bump in the ambient metric is (paper eq. 14), for the model's metric
(model.metric) and the planner's (planner.ambient); without torch, which the planner's run time
does not load.

The obstacle bump's width (its standard deviation) in eq. 14, as a share of the sphere's radius:
the sphere's surface lies 3 widths out, where the bump is 1% of its height. As wide as the
radius (the paper's), it did not move the grasp geodesics out of a sphere on a demo's path at
any eta: the ways round stay within a few centimetres of it, the bump is still 61% of its
height at the surface and 37% a diameter away, and as eta grows the cost of a way round
against the way through tends to a constant (the ratio of the integrals of the bump's square
root), so the geodesic stopped moving: at eta 1e7, 4 or 5 of the 8 (by where on the demo the
sphere sits) still within r + 1 cm of the centre. Chosen on
spheres at the middle of the grasp demos (widths r, r/2, r/3); checked on spheres a third and
two thirds along every grasp and pour demo, 3 and 5 cm (docs/usage.md).
"""

AMBIENT_WIDTH = 1.0 / 3.0  # the bump's standard deviation, as a share of the sphere's radius
