"""The shapes every layer shares: spheres (obstacles of the controller, of the planner's metric,
of a scenario and of a perception feed) and TCP poses. numpy only, at the root of the imports."""
