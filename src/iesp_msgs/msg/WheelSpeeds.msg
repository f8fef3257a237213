# Angular speed of each wheel about its spin axis, as the ABS wheel-speed sensors give it.
# Published by the plant every control period on /vehicle/wheel_speeds.
#
# Wheel order of every per-wheel array in iesp_msgs (and in the project's cores, configs and plots):
uint8 FL=0
uint8 FR=1
uint8 RL=2
uint8 RR=3
uint8 N_WHEELS=4

# stamp = sample time t_k (the lockstep key: every answer to this sample carries the same stamp);
# frame_id = "base_link"
std_msgs/Header header
# [rad/s] wheel angular speed, positive when the wheel rolls forward; index FL, FR, RL, RR
float64[4] omega
