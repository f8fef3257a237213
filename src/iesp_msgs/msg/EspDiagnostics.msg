# Stability controller internals for recording and plots, on /esp/diagnostics (not read by other ECUs).

# stamp = t_k of the sensor sample
std_msgs/Header header
# [rad] estimated body slip angle beta (from sensors only)
float64 beta_est
# [rad] reference slip angle, eq. 11
float64 beta_ref
# [rad/s] reference yaw rate, eq. 10
float64 psi_dot_ref
# [rad/s] adherence-limit yaw rate, eq. 14
float64 psi_dot_limit
# [rad] e_beta = beta - beta_ref, eq. 15
float64 e_beta
# [rad/s] e_psi_dot = psi_dot - min(psi_dot_ref, psi_dot_limit), eq. 16
float64 e_psi_dot
# [rad/s] Limit = psi_dot_ref - psi_dot_limit, eq. 17
float64 limit
# [N m] corrective yaw moment, positive counter-clockwise
float64 delta_m_yaw
# [%] engine torque cut
float64 engine_torque_cut
# [m/s] vehicle speed estimate
float64 speed_est
# [rad/s] the yaw-rate target actually used: the lowest of eq. 9-14, with the steering's sign
float64 psi_dot_target
# what the controller substituted or saturated this period, e.g. "yaw_rate_nan", "command_zeroed",
# "low_speed", "delta_m_yaw_saturated" (empty when every input was valid and nothing saturated)
string[] flags
# messages this node's lockstep join has dropped so far (duplicates, a finished sample's, overflow)
uint32 dropped
