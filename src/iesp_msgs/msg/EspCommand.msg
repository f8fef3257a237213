# Stability controller (IESP, linear ESC, none, or a user's) -> ABS, on /esp/command.
# Exactly one per control period, stamped with the sensor sample it answers.

uint8 STATUS_OK=0
# the controller is passive (e.g. the 'none' controller): all corrections are zero
uint8 STATUS_PASSIVE=1
# an input was NaN or out of range: the safe output (no correction, no cut) is sent
uint8 STATUS_INPUT_INVALID=2

# stamp = t_k of the sensor sample this command answers
std_msgs/Header header
# [N m] corrective change of brake torque per wheel (FL, FR, RL, RR), added by the ABS to the
# driver's brake; negative = release brake on that wheel (the ABS never commands below 0)
float64[4] brake_torque_request
# [%] engine torque cut, 0 (none) .. 100 (all torque removed)
float64 engine_torque_cut
# [N m] requested corrective yaw moment about the body z axis, positive counter-clockwise
float64 delta_m_yaw
# one of STATUS_*
uint8 status
