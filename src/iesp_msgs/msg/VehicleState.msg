# Ground-truth state of the simulated car, on /vehicle/ground_truth.
# For recording, scoring and the driver's view of the road: never read by the ECUs (IESP, ABS).
# Frames: "map" is the road frame (x, y horizontal, z up); "base_link" is the body at the GC
# (x forward, y left, z up), ISO 8855 / REP-103. Per-wheel arrays are FL, FR, RL, RR.

# stamp = sample time t_k; frame_id = "map"
std_msgs/Header header
# GC position [m] and body orientation in the map frame
geometry_msgs/Pose pose
# GC linear velocity [m/s] and body angular velocity [rad/s], both in base_link
geometry_msgs/Twist twist
# [m/s^2] GC acceleration in base_link (without gravity)
geometry_msgs/Vector3 accel
# [rad] Euler angles (z-y-x: yaw, then pitch, then roll), the same as pose.orientation
float64 roll
float64 pitch
float64 yaw
# [m/s] horizontal speed of the GC
float64 speed
# [rad] body slip angle beta = atan2(v_y, v_x) in the body frame
float64 beta
# [rad/s] yaw rate
float64 yaw_rate
# [rad] mean front road-wheel angle
float64 road_wheel_angle
# [rad/s] wheel angular speed
float64[4] wheel_speed
# [1] longitudinal slip sigma (positive when driving, negative when braking)
float64[4] slip_ratio
# [rad] tyre slip angle alpha
float64[4] slip_angle
# [N] tyre vertical load
float64[4] normal_force
# [N] tyre longitudinal and lateral force, in each wheel's own frame
float64[4] tyre_force_x
float64[4] tyre_force_y
# [1] inflation state: 1 = correctly inflated .. 0 = fully deflated
float64[4] inflation
# [m] suspension travel from static equilibrium, positive = compression
float64[4] suspension_travel
# [N m] brake torque acting on each wheel (after the hydraulic lag)
float64[4] brake_torque
# [N m] engine torque at the crankshaft
float64 engine_torque
