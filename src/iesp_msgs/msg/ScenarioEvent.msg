# One scenario event, an item of ScenarioEvents: the same shape for every event type (a burst, a
# friction patch, a side-wind gust, ...); the plant's handler of its type reads it
# (iesp_vehicle_sim/events.py lists the types and their parameters).

# 'at' is a simulated time [s]
uint8 TRIGGER_TIME = 0
# 'at' is the distance travelled by the car's centre of gravity since the start [m]
uint8 TRIGGER_POSITION = 1

# the event type: burst | friction_patch | side_wind (iesp_vehicle_sim.events.EVENT_TYPES)
string type
# TRIGGER_TIME or TRIGGER_POSITION
uint8 trigger
# [s] or [m], by trigger: when the event starts
float64 at
# the wheels it acts on, FL FR RL RR (all false: it acts on the body)
bool[4] wheels
# its numeric parameters in SI units, by name (e.g. mu_long_burst, force) ...
string[] names
# ... and their values, in the same order
float64[] values
