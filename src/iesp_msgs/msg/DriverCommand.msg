# What the driver (autopilot) does with the controls, on /driver/command.
# It answers the sensor sample of period k and carries that sample's stamp.

# stamp = t_k of the sensor sample this command answers
std_msgs/Header header
# [rad] requested front road-wheel angle delta, positive = left (ISO 8855)
float64 road_wheel_angle
# [1] throttle pedal: 0 = released .. 1 = floored
float64 throttle
# [1] brake pedal: 0 = released .. 1 = fully pressed
float64 brake_pedal
# [1] clutch pedal: 0 = released (clutch engaged) .. 1 = fully pressed (disengaged)
float64 clutch
# messages this node's lockstep join has dropped so far (duplicates, a finished sample's, overflow)
uint32 dropped
# what it saw on its input's wire this period (iesp_common.flags.WIRE_FLAGS: a sample missing,
# a malformed message), empty when nothing
string[] flags
