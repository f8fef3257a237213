"""Shared ROS-free pieces of the IESP project: wheel order, fuzzy compiler, load transfer."""
