"""Driver: ROS-free kinematic + fuzzy pilot and trajectory geometry (core) plus thin nodes."""
