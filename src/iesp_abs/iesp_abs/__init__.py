"""ABS ECU: ROS-free fuzzy brake modulator and brake distributor (core) plus thin nodes."""
