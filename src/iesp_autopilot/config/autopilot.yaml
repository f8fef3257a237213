# The paper's automatic pilot (section 3): kinematic pilot (eq. 3) + fuzzy pilot in parallel.
# Units SI, angles rad. ISO 8855 axes: y left, yaw CCW positive; lateral error > 0 = car LEFT of
# the path; a RIGHT bend has negative curvature and negative steer.
vehicle:
  wheelbase: 2.709          # m, l of eq. 3 (what the driver "knows" of his car; the scenario may override)

kinematic:                  # delta_k = atan(l * kappa(s + V * preview_time))   (eq. 3, kappa = 1/rho)
  preview_time: 0.25        # s
  understeer_gradient: 0.0  # rad/(m/s^2): learnt understeer feed-forward (0 = eq. 3 alone)

fuzzy_pilot:                # delta_f = FIS(PreviewErr, YawRateErr)
  preview_time: 0.35        # s: PreviewErr = e_y + V * preview_time * sin(e_psi)   (GC position, yaw angle, speed)
                            #    YawRateErr = psi_dot - V * kappa(s)                (yaw rate, speed)
  integral_gain: 0.1        # rad/(m s): lateral trim, delta_i = -ki int e_y dt (understeer adaptation)
  integral_limit: 0.06      # rad (more drives the saloon's front axle past its peak at 0.71 g: diverges)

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
