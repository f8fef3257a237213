"""Vehicle plant: ROS-free car and tyre model (core) plus thin ROS 2 nodes."""
