# ABS -> plant: what the actuators are asked to do, on /abs/actuators.
# Exactly one per control period, stamped with the sensor sample it answers.

# stamp = t_k of the sensor sample this command answers
std_msgs/Header header
# [N m] brake torque demand per wheel (FL, FR, RL, RR), >= 0; the hydraulics add their own lag
float64[4] brake_torque
# [1] throttle 0..1 after the stability controller's engine torque cut
float64 throttle
# [%] the torque cut that was applied to the throttle (for the record)
float64 engine_torque_cut
# true where the ABS is modulating that wheel's brake to avoid lock
bool[4] abs_active
# what the ABS substituted or saturated this period (``iesp_abs.abs.FLAG_TEXT``), empty when none
string[] flags
# messages this node's lockstep join has dropped so far (duplicates, a finished sample's, overflow)
uint32 dropped
