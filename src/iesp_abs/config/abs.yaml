# ABS ECU calibration (paper section 4, Figure 9). Units SI. Wheel order FL, FR, RL, RR.
vehicle:
  mass: 1500.0
  lf: 1.084                 # saloon: 40 % of 2.709 m (tests/unit/test_ecu_calibration.py)
  lr: 1.625
  track_front: 1.552
  track_rear: 1.551
  h_g: 0.55
  wheel_radius: 0.31
  k_roll_ratio: 1.705       # K_rollF / K_rollR (eq. 7): saloon springs + bars + tyres, 63 % front

brakes:
  pedal_torque: 6000.0      # N m, total driver brake torque at full pedal (distributed by load)
  max_torque: [2500.0, 2500.0, 1200.0, 1200.0]   # N m, actuator limit per wheel (saloon brakes)
  mu_lock: 1.1              # -, static lock cap: torque <= mu_lock * Fz * r_w

modulator:
  use_true_slip: false      # the paper's shortcut ("real slip for simplicity"): off by default
  rate_gain: 20.0           # 1/s, apply-factor rate at modulator output 1 (5-10 cycles/s on the plant)
  factor_min: 0.0
  v_min: 2.0                # m/s: below it slip is undefined and the modulator lets the request through
  slip_rate_tau: 0.01       # s, first-order filter on the slip derivative
  accel_tolerance: 0.0      # m/s^2, reference-speed slope margin around the measured a_x: none, the
                            # pitched accelerometer already reads ~0.3 m/s^2 more deceleration at 0.9 g
  accel_select: 0.5         # m/s^2

fuzzy:
  modulator:
    type: mamdani
    inputs:
      Demand:               # per-wheel request (driver + IESP) / max_torque, -
        universe: [0.0, 1.0, 101]
        terms:
          Z: [trap, 0.0, 0.0, 0.02, 0.05]
          S: [trap, 0.02, 0.05, 0.3, 0.5]
          B: [trap, 0.3, 0.5, 1.0, 1.0]
      Slip:                 # longitudinal slip, > 0 braking, -
        universe: [-0.2, 1.0, 241]
        terms:
          Z: [trap, -0.2, -0.2, 0.04, 0.10]
          Opt: [tri, 0.04, 0.12, 0.21]     # mu within 10 % of the peak over 0.1-0.3 (dry), 0.07-0.25 (wet)
          High: [trap, 0.15, 0.24, 1.0, 1.0]
      SlipRate:             # d(slip)/dt, 1/s
        universe: [-20.0, 20.0, 401]
        terms:
          N: [trap, -20.0, -20.0, -3.0, -0.5]
          Z: [tri, -3.0, 0.0, 3.0]
          P: [trap, 0.5, 3.0, 20.0, 20.0]
    output:
      name: ApplyRate       # d(apply factor)/dt / rate_gain: > 0 apply, < 0 release
      universe: [-1.0, 1.0, 201]
      defuzzify: centroid
      safe_value: 0.0       # hold the apply factor
      terms:
        DecB: [tri, -1.5, -1.0, -0.5]
        DecS: [tri, -0.8, -0.4, 0.0]
        Hold: [tri, -0.15, 0.0, 0.15]
        IncS: [tri, 0.0, 0.15, 0.3]
        IncB: [tri, 0.2, 0.5, 0.8]
    # [Demand, Slip, SlipRate, ApplyRate]; null = any
    rules:
      - [Z, null, null, IncB]         # no demand: follow the request
      - [S, Z, N, IncB]               # recovered and still recovering: re-apply fast
      - [S, Z, Z, IncS]               # below the target: build up slowly (staged re-apply)
      - [S, Z, P, IncS]
      - [B, Z, N, IncB]
      - [B, Z, Z, IncS]
      - [B, Z, P, IncS]
      - [null, Opt, N, IncS]          # in the band, slip falling: add a little
      - [null, Opt, Z, Hold]          # in the band: hold
      - [null, Opt, P, DecB]          # in the band but rising fast: incipient lock, dump
      - [null, High, N, Hold]         # past the band, recovering: wait
      - [null, High, Z, DecB]
      - [null, High, P, DecB]
