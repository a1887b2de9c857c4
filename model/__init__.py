"""Learning: demonstration datasets, the VAE on R^P x S^Q, its induced metric, checkpoints.

Also holds the small YAML/config helpers every other package uses (`config_io`): `model` sits
just above `geometry` in the one direction of imports (geometry <- model <- planner, controller
<- replanning, robots, sim <- app).
"""
