# Stability controller internals for recording and plots, on /esp/diagnostics (not read by other ECUs).

# bits of flags
uint32 FLAG_INPUT_NAN=1
uint32 FLAG_INPUT_SATURATED=2
uint32 FLAG_LOW_SPEED=4
uint32 FLAG_LIMIT_ACTIVE=8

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
# bit set of FLAG_*
uint32 flags
