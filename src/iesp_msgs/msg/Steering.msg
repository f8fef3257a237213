# Steering sensor: the angle the steering system actually has, on /vehicle/steering.
# Angles follow ISO 8855 / REP-103 (z up): positive = steer to the left.

# stamp = sample time t_k; frame_id = "base_link"
std_msgs/Header header
# [rad] hand-wheel (steering-wheel) angle = road_wheel_angle * steering ratio
float64 steering_wheel_angle
# [rad] mean front road-wheel angle delta
float64 road_wheel_angle
