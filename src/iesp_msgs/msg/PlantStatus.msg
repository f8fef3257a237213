# The plant's lockstep bookkeeping, on /vehicle/status: one per control period.

uint8 MODE_LOCKSTEP=0
uint8 MODE_REALTIME=1

uint8 FAILSAFE_NONE=0
# a command did not arrive in time: the last one is held
uint8 FAILSAFE_HOLD=1
# a command has been missing for longer than the hold time: brakes released, throttle zero
uint8 FAILSAFE_RELEASE=2

# stamp = sample time t_k
std_msgs/Header header
# control periods completed since the start
uint64 step
# MODE_*
uint8 mode
# FAILSAFE_*
uint8 failsafe
# names of the inputs that were missing at the last timeout, empty when none
string[] missing
# the inputs (topics) the plant goes on without since they missed a timeout (their node lost or
# frozen), until they answer again; empty when none
string[] lost
# number of control periods so far that hit the timeout
uint32 timeouts
# [periods] real-time mode: how many samples older than the one the plant stepped from the commands
# it applied are (0: they answer that very sample; the oldest of the driver's and the ABS's
# command; before a command has arrived, counted from sample -1). Lockstep: always 0.
uint32 command_age
# commands dropped so far by the lockstep gate (a duplicate, or an answer to another sample than the awaited one)
uint32 dropped
# commands refused so far (non-finite or malformed values: treated as missing, the fail-safe applies)
uint32 refused
# security alarms of the period [t_k-1, t_k]: "foreign_publisher:<topic>" when the plant refused
# commands of a publisher that is not the topic's (iesp_common.guard); empty when none
string[] flags
