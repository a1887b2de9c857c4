"""The application: the control loop that joins a clock, a robot, the controller, the
re-planner and the run's observers; the runs, campaigns and command lines built on it."""
