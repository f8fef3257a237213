# A tyre burst, from the scenario to the plant, on /scenario/burst (reliable, transient local).

# stamp = time of publication; frame_id unused
std_msgs/Header header
# wheel that bursts: WheelSpeeds.FL, FR, RL or RR
uint8 wheel
# simulated time at which the deflation starts
builtin_interfaces/Time start_time
# [s] time from start to complete deflation (3 s in the paper), > 0
float64 deflation_duration
# [1] longitudinal friction coefficient of the deflated tyre (the paper varies 0.8 .. 0.05)
float64 mu_long_burst
# [1] transversal friction coefficient of the deflated tyre
float64 mu_trasv_burst
