# The scenario's events, all of them, once, on /scenario/events (reliable, transient local); an
# empty list says the scenario has none (the plant's lockstep start waits for this message).

# stamp = time of publication; frame_id unused
std_msgs/Header header
ScenarioEvent[] events
