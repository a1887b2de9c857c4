"""Hardware adapters: real robots behind the interface the control loop reads and writes."""
