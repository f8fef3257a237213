# The paper's automatic pilot (section 3): kinematic pilot (eq. 3) + fuzzy pilot in parallel.
# Units SI, angles rad. ISO 8855 axes: y left, yaw CCW positive; lateral error > 0 = car LEFT of
# the path; a RIGHT bend has negative curvature and negative steer.
vehicle:
  wheelbase: 2.709          # m, l of eq. 3 (what the driver "knows" of his car; the scenario may override)

kinematic:                  # delta_k = atan(l * kappa_p) + U(a), kappa_p = kappa(s + V t_kin)   (eq. 3, kappa = 1/rho)
  # learnt understeer U(a) = K a / (1 - (a / a_lim)^2), a = V^2 kappa_p: the saloon's steady-state
  # steering measured in-process (constant-radius runs, driver alone: 0.0015 rad at 1.2 m/s^2, 0.0038
  # at 2.8, 0.010 at 5.0, 0.030 at 7.0 m/s^2 on the 100 m bend at 95 km/h), fitted within 5 %. Without
  # it eq. 3 gives a quarter of the steering the car needs at 250 km/h (K V^2 = 6 m against l = 2.7 m)
  # and the feedback has to make up the rest, late.
  understeer_gradient: 0.00125          # rad/(m/s^2): K (0 = eq. 3 alone)
  understeer_limit_acceleration: 8.26   # m/s^2: a_lim (0 = linear K a); |a|/a_lim is clamped at 0.9

fuzzy_pilot:                # delta_f = g_o * FIS(g_p * PreviewErr, g_r * YawRateErr)
  # PreviewErr = e_y + V * t_f * sin(e_psi)   (GC position, direction, speed)
  # YawRateErr = psi_dot - V * kappa(s)       (yaw rate, speed)
  # e_psi = (yaw + course_weight * (course - yaw)) - path heading; course = direction of the GC's motion.
  course_weight: 0.65       # 1 (0 = the paper's yaw). With the yaw alone, the sideslip (about 2 deg at
                            # 0.71 g) biases PreviewErr by -V t_f beta: 0.43 m outside the 100 m bend at
                            # 95 km/h with this schedule; the course alone lags the yaw and the loop
                            # rings (limit cycles at 30 and 130-250 km/h). 0.65: 0.26 m in the bend,
                            # every lane change and step damped (tests/unit/test_autopilot_stability.py).
  integral_limit: 0.06      # rad, clamp of the lateral trim delta_i = -ki int e_y dt (ki: speed_schedule)

# Speed schedule (beyond the paper): piecewise linear in the perceived speed V, held beyond the ends.
# With fixed gains the path loop's natural frequency grows with V (a heading error becomes a lateral
# error V times faster, and the car's yaw gain r/delta = V / (l + K V^2) peaks near 150 km/h) while
# the 0.1 s reaction delay's phase lag stays: the paper's driver rang at 30 km/h (damping about 0.3)
# and fell into limit cycles above 95 km/h (1.3-2 Hz). The gains come from a design rule on the
# linearised loop (quasi-static car, FIS slopes about 0.15 rad/m and 0.15 rad/(rad/s) near zero):
#   G = V / (l + K V^2);  g_r = c / (0.15 G)   (yaw-rate loop gain c = 0.3)
#   g_p = wn^2 (1 + c) / (0.15 V G);  t_f = 2 zeta / wn   (zeta = 0.7)
# so the lateral error behaves like a 2nd-order system of natural frequency wn and damping zeta:
# wn = 2.0, 2.5, 2.0, 2.0, 2.0, 1.5, 1.5 rad/s at the knots below (lower at 200-250 km/h where the
# delay and the car's lightly damped yaw leave less phase; 2.0 at 30 km/h where the course lags).
# Preview distance V t_f grows with speed (5.8 m at 30 km/h, 65 m at 250 km/h), the PreviewErr gain
# falls as 1/(V G). The integral trim is off (0): with the understeer feed-forward and the course
# it is not needed, and any integral gain large enough to matter overshoots the step by > 15 %.
speed_schedule:
  speed:                  [8.333, 16.667, 26.389, 36.111, 44.444, 55.556, 69.444]  # m/s (30 60 95 130 160 200 250 km/h)
  kinematic_preview_time: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25]              # s, t_kin of eq. 3's preview point
  fuzzy_preview_time:     [0.7, 0.56, 0.7, 0.7, 0.7, 0.933, 0.933]                # s, t_f of PreviewErr
  preview_error_gain:     [1.3957, 0.596, 0.1782, 0.1154, 0.0909, 0.0415, 0.0353] # 1, g_p (on PreviewErr)
  yaw_rate_error_gain:    [0.671, 0.3667, 0.2713, 0.2403, 0.233, 0.2364, 0.2516]  # 1, g_r (on YawRateErr)
  output_gain:            [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]                     # 1, g_o (on SteerCorrection)
  integral_gain:          [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]                     # rad/(m s), ki of the trim

# Yaw observer (beyond the paper, issue 17): the driver's estimate of a steady yaw disturbance (the
# braking yaw moment of a mu-split, a side wind) in road-wheel angle, steered against. d_hat = low-pass
# (time_constant) of [the steering the seen yaw rate r needs on the learnt handling curve,
# atan(l r / V) + U(V r), minus the commanded steering lagged by model_lag]; the pilot adds
# -gain * w * d_hat, w = max(0, 1 - |V^2 kappa| / fade_acceleration). With a right model the loop
# cancels (d_hat -> the disturbance with time_constant, whatever the path loop does), so it adds the
# sustained counter-steer that the old driver's strong integral trim gave without the trim's overshoot
# of the 1 m step. Why each value (measured in-process, scenarios/straight_mu_split_braking.yaml and
# tests/unit/test_autopilot_stability.py): gain 1 (full compensation; 0.6 still spins the mu-split);
# time_constant 0.45 s (0.3 s rings at 30 and 250 km/h, 0.6 s catches the yaw too late: 2-3.7 m);
# model_lag 0.175 s (the 0.1 s reaction delay plus the car's yaw lag); limit 0.1 rad (with the
# fuzzy pilot's 0.09 rad: the 0.15 rad the mu-split needs at 60 km/h); min_speed 10 m/s (held below:
# atan(l r / V) is ill-conditioned as V -> 0, and 5 m/s leaves a 0.8 deg/s yaw ripple in the 30 km/h
# step); fade_acceleration 4 m/s^2 (the handling curve is steep near the grip limit, dU/da = 22 K at
# 0.71 g: there the inverse model turns yaw-rate noise into steering and the driver cannot tell a burst
# from his car's limit; off in the 0.71 g bend, so the paper's headline without the IESP still spins).
# Without this section (or gain 0): no observer, the paper's pilot.
yaw_observer:
  gain: 1.0                 # 1, fraction of d_hat steered against (0 = off)
  time_constant: 0.45       # s, low-pass of the estimate
  model_lag: 0.175          # s, first-order lag from the command to the seen yaw rate
  limit: 0.1                # rad, |d_hat| clamp
  min_speed: 10.0           # m/s, d_hat held below this perceived speed
  fade_acceleration: 4.0    # m/s^2, the counter-steer fades to 0 at this path lateral acceleration

reaction_delay: 0.1         # s, the pilot acts on what it saw this long ago (rounded to whole periods)

steering:                   # road-wheel angle limits (hand wheel = ratio x these)
  max_angle: 0.6            # rad
  max_rate: 1.0             # rad/s (about 900 deg/s at the hand wheel with ratio 16)

clutch:                     # the pilot presses the clutch (1) below this speed (no stall), else 0
  press_below_speed: 2.0    # m/s

speed_holder:               # PI on speed, used only when the scenario enables it
  kp: 0.15                  # throttle per m/s of speed deficit
  ki: 0.08                  # throttle per (m/s s)
  throttle_initial: 0.07    # integrator start (about the cruise throttle at 95 km/h)

fuzzy:
  steering:
    type: mamdani
    inputs:
      PreviewErr:           # m, + = car (its preview point) left of the path
        universe: [-3.0, 3.0, 601]
        terms:
          NB: [trap, -3.0, -3.0, -0.45, -0.18]
          NS: [tri, -0.45, -0.18, 0.0]
          Z:  [tri, -0.18, 0.0, 0.18]
          PS: [tri, 0.0, 0.18, 0.45]
          PB: [trap, 0.18, 0.45, 3.0, 3.0]
      YawRateErr:           # rad/s, + = turning more to the left than the path
        universe: [-1.0, 1.0, 401]
        terms:
          NB: [trap, -1.0, -1.0, -0.75, -0.3]
          NS: [tri, -0.75, -0.3, 0.0]
          Z:  [tri, -0.3, 0.0, 0.3]
          PS: [tri, 0.0, 0.3, 0.75]
          PB: [trap, 0.3, 0.75, 1.0, 1.0]
    output:
      name: SteerCorrection # rad, added to the kinematic pilot's angle
      universe: [-0.12, 0.12, 481]
      defuzzify: centroid
      safe_value: 0.0
      terms:
        N3: [tri, -0.12, -0.09, -0.06]
        N2: [tri, -0.09, -0.05, -0.02]
        N1: [tri, -0.05, -0.02, 0.0]
        Z:  [tri, -0.02, 0.0, 0.02]
        P1: [tri, 0.0, 0.02, 0.05]
        P2: [tri, 0.02, 0.05, 0.09]
        P3: [tri, 0.06, 0.09, 0.12]
    # [PreviewErr, YawRateErr, SteerCorrection]: steer against both errors (a car left of the
    # path or turning too far left steers right); index sum, saturating at +-3.
    rules:
      - [NB, NB, P3]
      - [NB, NS, P3]
      - [NB, Z, P2]
      - [NB, PS, P1]
      - [NB, PB, Z]
      - [NS, NB, P3]
      - [NS, NS, P2]
      - [NS, Z, P1]
      - [NS, PS, Z]
      - [NS, PB, N1]
      - [Z, NB, P2]
      - [Z, NS, P1]
      - [Z, Z, Z]
      - [Z, PS, N1]
      - [Z, PB, N2]
      - [PS, NB, P1]
      - [PS, NS, Z]
      - [PS, Z, N1]
      - [PS, PS, N2]
      - [PS, PB, N3]
      - [PB, NB, Z]
      - [PB, NS, N1]
      - [PB, Z, N2]
      - [PB, PS, N3]
      - [PB, PB, N3]
