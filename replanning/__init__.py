"""Re-planning for the control loop: the geodesic re-planner, the planner process it runs in, the
packing of its answers, and how the loop gets them (lock-step or asynchronous). Uses `planner`
and `controller`; `controller` never uses it.
"""
