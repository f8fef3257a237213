# The paper's section-5 test matrix (sections 5-6 of shared/paper/iesp-fuzzy-esp-tyre-burst.md):
# 4 burst wheels x mu_burst (mu_long = mu_trasv) 0.8, 0.6, 0.4, 0.2, 0.05 x trajectory (straight road
# with stop aside, 100 m and 50 m right bends) x speeds x controller (IESP, linear ESC, none):
# 4 x 5 x (5 + 3 + 3) x 3 = 660 scenarios. Undamaged tyres mu 0.9 on a dry road, 3 s deflation.
#
# Bend speeds: only speeds the car can take before the burst. The saloon's steady lateral limit is
# about 0.8 g on mu 0.9 (README: 0.805 g at 26 m/s, front-axle limited); the paper's example asks
# 95 km/h on 100 m = 0.71 g (88 % of the limit). 100 m: 60, 80, 95 km/h = 0.28, 0.50, 0.71 g;
# 50 m: 50, 60, 65 km/h = 0.39, 0.57, 0.66 g (70 km/h would be 0.77 g, 96 % of the limit: the
# undamaged car already slides; kept out, as scenarios/generate_matrix.py does).
#
# Straight road: the stop aside pulls over 3 m in 4 s of travel (0.15 g at most at any speed; a fixed
# 100 m would ask 1.18 g at 250 km/h, more than the car has). Up to 250 km/h: the saloon (103 kW, 0.92 driveline, Cd A 0.64 m^2) tops out at
# about 215 km/h (94.8 kW at the wheels = aero + rolling drag at about 60 m/s). It holds 200 km/h;
# it cannot hold 250 km/h: that run STARTS at 250 km/h with the speed holder asking for it (the
# engine power-limited) and the car coasts down to about 240 km/h by the burst at t = 3 s.
# The engine torque is the car file's (320 N m) throughout (vary.max_engine_torque to vary it).
name: paper
description: the paper's section-5 matrix (4 wheels x 5 mu_burst x straight/100 m/50 m x speeds x iesp/linear/none)
base: ../scenarios/paper_bend100_rr_burst_iesp.yaml
vary:
  burst_wheel: [FL, FR, RL, RR]
  mu_burst: [0.8, 0.6, 0.4, 0.2, 0.05]
  trajectory: [straight, bend100, bend50]
  speed_kmh:
    straight: [95, 130, 160, 200, 250]
    bend100: [60, 80, 95]
    bend50: [50, 60, 65]
  controller: [iesp, linear, none]
