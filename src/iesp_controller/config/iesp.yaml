# IESP ECU calibration (paper section 4). Units SI, angles rad. ISO 8855 axes: x forward,
# y left, z up; positive yaw rate / yaw moment = counter-clockwise seen from above.
# An ECU is calibrated: these are the controller's own vehicle figures, not the plant's file.
vehicle:
  mass: 1500.0              # kg
  lf: 1.084                 # m, CG to front axle (saloon.yaml, 60/40 split)
  lr: 1.625                 # m, CG to rear axle (the paper's b)
  track_front: 1.552        # m (c_F of eq. 21, full track: see the iesp_controller README, Algorithm)
  track_rear: 1.551         # m (c_R of eq. 22)
  h_g: 0.55                 # m, CG height
  wheel_radius: 0.31        # m
  k_roll_ratio: 1.705       # K_rollF / K_rollR (eq. 7), saloon roll_stiffness()
  cornering_stiffness_rear: 108000.0   # N/rad, rear axle, linear single-track observer (identified on the
                                       # saloon in steady cornering at 0.25-0.4 g: 107-112 kN/rad)

reference:                  # eq. 9-14
  k_us: 0.0012              # s^2/m^2 (eq. 10)
  k_ps: 0.0055              # s^2     (eq. 11); m*lf/(l*C_r) = 0.0056 for the figures above
  mu_y_max: 0.72            # - (eq. 13-14): the usable lateral adherence the ECU assumes. The saloon on mu 0.9
                            #   reaches only 0.69-0.70 g in steady cornering at 26 m/s (steer -3.7 -> -4.3 deg:
                            #   a_y 6.76 -> 6.80 m/s^2), so 0.9 would ask for a yaw rate the car cannot give
  v_min: 3.0                # m/s: below it the references are zero and the control is off
  mu_y_max_fault: 0.6       # usable adherence once a tyre fault is latched (eq. 13-14, 17): a flat tyre's axle
                            #   cannot reach the sound car's limit, the torque cut and the yaw target follow

estimator:                  # slip-angle estimator (complementary filter) and speed estimator
  tau_linear: 0.7           # s, blend time constant towards the single-track beta in the linear range
  tau_nonlinear: 3.0        # s, the same when |a_y| > ay_linear or the two estimates disagree
  ay_linear: 6.0            # m/s^2: above it (beyond the linear tyre range) tau_nonlinear is used; the saloon's
                            #   rear secant stiffness at 0.7 g is 83 kN/rad (108 at 0.25-0.4 g): the linear model reads low there
  disagreement: 0.05        # rad, |beta_kin - beta_lin| above which the observer is distrusted
  beta_max: 1.0             # rad, estimate clamp
  accel_tolerance: 0.5      # m/s^2, reference-speed slope margin around the measured a_x
  accel_select: 0.5         # m/s^2, |a_x| above it selects max (braking) / min (traction) wheel
  roll_gain: 0.095          # a_y,meas = (1 + roll_gain) a_y on the rolling body (saloon: 4.9 deg/g; identified 7.20/6.56 m/s^2)
  fault_c_scale: 0.6        # rear axle stiffness / C_r once a rear tyre fault is latched: (1 + 0.2) / 2, a deflated
                            #   tyre keeps about 20 % of its cornering stiffness (anchors.md, McHenry)
  wheel_outlier: 0.3        # a wheel spinning > 30 % slower than the median of the others (locked / burst) is left
                            # out of the speed estimate (null = off)

control:
  dt_nominal: 0.005         # s, control period (used when a tick brings an invalid dt)
  delta_m_yaw_max: 5000.0   # N m, saturation of the corrective yaw moment (all controllers)

activation:                 # production-ESC dead bands (iesp.py ActivationParams): the fuzzy controllers see
                            # the errors beyond them, so the IESP is passive (0 N m, no cut) in normal driving
  beta_err: 0.01            # rad
  psi_dot_err: 0.04         # rad/s
  limit: 0.1                # rad/s, eq. 17
  fault_scale: 0.0          # band multiplier once a tyre fault is latched (0: no dead band, the paper's IESP)

fuzzy:
  delta_m_yaw:
    type: mamdani
    inputs:
      BetaErr:              # e_beta = beta - beta_ref, rad (eq. 15)
        universe: [-0.2, 0.2, 401]
        terms:
          NB: [trap, -0.2, -0.2, -0.08, -0.03]
          NS: [tri, -0.08, -0.03, 0.0]
          Z:  [tri, -0.03, 0.0, 0.03]
          PS: [tri, 0.0, 0.03, 0.08]
          PB: [trap, 0.03, 0.08, 0.2, 0.2]
      PsidotErr:            # e_psi_dot = psi_dot - target, rad/s (eq. 16)
        universe: [-1.0, 1.0, 401]
        terms:
          NB: [trap, -1.0, -1.0, -0.25, -0.08]
          NS: [tri, -0.25, -0.08, 0.0]
          Z:  [tri, -0.08, 0.0, 0.08]
          PS: [tri, 0.0, 0.08, 0.25]
          PB: [trap, 0.08, 0.25, 1.0, 1.0]
    output:
      name: DeltaMyaw       # N m, positive = counter-clockwise corrective moment
      universe: [-5000.0, 5000.0, 1001]
      defuzzify: centroid
      safe_value: 0.0
      terms:
        N4: [tri, -6250.0, -5000.0, -3750.0]
        N3: [tri, -5000.0, -3750.0, -2500.0]
        N2: [tri, -3750.0, -2500.0, -1250.0]
        N1: [tri, -2500.0, -1250.0, 0.0]
        Z:  [tri, -1250.0, 0.0, 1250.0]
        P1: [tri, 0.0, 1250.0, 2500.0]
        P2: [tri, 1250.0, 2500.0, 3750.0]
        P3: [tri, 2500.0, 3750.0, 5000.0]
        P4: [tri, 3750.0, 5000.0, 6250.0]
    # [BetaErr, PsidotErr, DeltaMyaw]. The moment has the sign of e_beta and the opposite
    # sign of e_psi_dot; when the two disagree the beta term wins (stability first), the
    # yaw-rate (path) correction acts alone once BetaErr is Z (paper, Figure 12).
    rules:
      - [NB, NB, N2]
      - [NB, NS, N3]
      - [NB, Z,  N4]
      - [NB, PS, N4]
      - [NB, PB, N4]
      - [NS, NB, N1]
      - [NS, NS, N1]
      - [NS, Z,  N2]
      - [NS, PS, N3]
      - [NS, PB, N4]
      - [Z,  NB, P3]
      - [Z,  NS, P1]
      - [Z,  Z,  Z]
      - [Z,  PS, N1]
      - [Z,  PB, N3]
      - [PS, NB, P4]
      - [PS, NS, P3]
      - [PS, Z,  P2]
      - [PS, PS, P1]
      - [PS, PB, P1]
      - [PB, NB, P4]
      - [PB, NS, P4]
      - [PB, Z,  P4]
      - [PB, PS, P3]
      - [PB, PB, P2]

  engine_torque_cut:
    type: sugeno
    inputs:
      Limit:                # |psi_dot_ref| - psi_dot_limit, rad/s (eq. 17)
        universe: [-0.5, 0.5, 201]
        terms:
          N: [trap, -0.5, -0.5, 0.0, 0.05]
          S: [tri, 0.0, 0.05, 0.12]
          M: [tri, 0.05, 0.12, 0.2]
          B: [trap, 0.12, 0.2, 0.5, 0.5]
    output:
      name: EngineTorqueCut # %, Table 1
      safe_value: 0.0
      constants: {Z: 0.0, S: 30.0, M: 60.0, B: 95.0}
    rules:
      - [N, Z]
      - [S, S]
      - [M, M]
      - [B, B]

fault_detector:             # tyre burst / deflation from the wheel speeds (fault.py)
  over_read: 0.02           # an undriven wheel > 2 % faster than its axle partner: rolling radius lost (sound
                            #   rear pair in the 0.71 g bend: < 0.03 %; a deflating RR passes 2 % 0.7 s after the burst)
  over_read_driven: 0.12    # the same on the driven axle (inner-wheel traction slip reaches 8 % at 0.7 g)
  over_read_max: 0.25       # beyond it the partner is the slow (faulty) one
  under_read: 0.3           # a wheel > 30 % slower than its partner: flat tyre stopping
  tau: 0.2                  # s, deviation filter
  confirm: 0.1              # s
  ax_max: 2.5               # m/s^2
  v_min: 5.0                # m/s
  v_clear: 0.5              # m/s: at standstill the latched fault is cleared
  brake_gate: 250.0         # N m: a corrective brake above it (about 2 % brake slip) holds the test on that axle
