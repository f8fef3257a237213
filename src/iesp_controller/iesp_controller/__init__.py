"""IESP ECU: ROS-free reference model, estimator, fuzzy controllers, dispenser (core) plus thin nodes."""
