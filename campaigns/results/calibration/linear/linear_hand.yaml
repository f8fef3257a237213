# the hand calibration of linear: src/iesp_controller/config/iesp.yaml, src/iesp_controller/config/linear_esc.yaml merged
vehicle:
  mass: 1500.0
  lf: 1.084
  lr: 1.625
  track_front: 1.552
  track_rear: 1.551
  h_g: 0.55
  wheel_radius: 0.31
  k_roll_ratio: 1.705
  cornering_stiffness_rear: 108000.0
reference:
  k_us: 0.0012
  k_ps: 0.0055
  mu_y_max: 0.72
  v_min: 3.0
  mu_y_max_fault: 0.6
estimator:
  tau_linear: 0.7
  tau_nonlinear: 3.0
  ay_linear: 6.0
  disagreement: 0.05
  beta_max: 1.0
  accel_tolerance: 0.5
  accel_select: 0.5
  roll_gain: 0.095
  fault_c_scale: 0.6
  wheel_outlier: 0.3
control:
  dt_nominal: 0.005
  delta_m_yaw_max: 5000.0
activation:
  beta_err: 0.01
  psi_dot_err: 0.04
  limit: 0.1
  fault_scale: 0.0
fuzzy:
  delta_m_yaw:
    type: mamdani
    inputs:
      BetaErr:
        universe:
        - -0.2
        - 0.2
        - 401
        terms:
          NB:
          - trap
          - -0.2
          - -0.2
          - -0.08
          - -0.03
          NS:
          - tri
          - -0.08
          - -0.03
          - 0.0
          Z:
          - tri
          - -0.03
          - 0.0
          - 0.03
          PS:
          - tri
          - 0.0
          - 0.03
          - 0.08
          PB:
          - trap
          - 0.03
          - 0.08
          - 0.2
          - 0.2
      PsidotErr:
        universe:
        - -1.0
        - 1.0
        - 401
        terms:
          NB:
          - trap
          - -1.0
          - -1.0
          - -0.25
          - -0.08
          NS:
          - tri
          - -0.25
          - -0.08
          - 0.0
          Z:
          - tri
          - -0.08
          - 0.0
          - 0.08
          PS:
          - tri
          - 0.0
          - 0.08
          - 0.25
          PB:
          - trap
          - 0.08
          - 0.25
          - 1.0
          - 1.0
    output:
      name: DeltaMyaw
      universe:
      - -5000.0
      - 5000.0
      - 1001
      defuzzify: centroid
      safe_value: 0.0
      terms:
        N4:
        - tri
        - -6250.0
        - -5000.0
        - -3750.0
        N3:
        - tri
        - -5000.0
        - -3750.0
        - -2500.0
        N2:
        - tri
        - -3750.0
        - -2500.0
        - -1250.0
        N1:
        - tri
        - -2500.0
        - -1250.0
        - 0.0
        Z:
        - tri
        - -1250.0
        - 0.0
        - 1250.0
        P1:
        - tri
        - 0.0
        - 1250.0
        - 2500.0
        P2:
        - tri
        - 1250.0
        - 2500.0
        - 3750.0
        P3:
        - tri
        - 2500.0
        - 3750.0
        - 5000.0
        P4:
        - tri
        - 3750.0
        - 5000.0
        - 6250.0
    rules:
    - - NB
      - NB
      - N2
    - - NB
      - NS
      - N3
    - - NB
      - Z
      - N4
    - - NB
      - PS
      - N4
    - - NB
      - PB
      - N4
    - - NS
      - NB
      - N1
    - - NS
      - NS
      - N1
    - - NS
      - Z
      - N2
    - - NS
      - PS
      - N3
    - - NS
      - PB
      - N4
    - - Z
      - NB
      - P3
    - - Z
      - NS
      - P1
    - - Z
      - Z
      - Z
    - - Z
      - PS
      - N1
    - - Z
      - PB
      - N3
    - - PS
      - NB
      - P4
    - - PS
      - NS
      - P3
    - - PS
      - Z
      - P2
    - - PS
      - PS
      - P1
    - - PS
      - PB
      - P1
    - - PB
      - NB
      - P4
    - - PB
      - NS
      - P4
    - - PB
      - Z
      - P4
    - - PB
      - PS
      - P3
    - - PB
      - PB
      - P2
  engine_torque_cut:
    type: sugeno
    inputs:
      Limit:
        universe:
        - -0.5
        - 0.5
        - 201
        terms:
          N:
          - trap
          - -0.5
          - -0.5
          - 0.0
          - 0.05
          S:
          - tri
          - 0.0
          - 0.05
          - 0.12
          M:
          - tri
          - 0.05
          - 0.12
          - 0.2
          B:
          - trap
          - 0.12
          - 0.2
          - 0.5
          - 0.5
    output:
      name: EngineTorqueCut
      safe_value: 0.0
      constants:
        Z: 0.0
        S: 30.0
        M: 60.0
        B: 95.0
    rules:
    - - N
      - Z
    - - S
      - S
    - - M
      - M
    - - B
      - B
fault_detector:
  over_read: 0.02
  over_read_driven: 0.12
  over_read_max: 0.25
  under_read: 0.3
  tau: 0.2
  confirm: 0.1
  ax_max: 2.5
  v_min: 5.0
  v_clear: 0.5
  brake_gate: 250.0
linear_esc:
  kp_psi_dot: 12000.0
  ki_psi_dot: 20000.0
  kd_psi_dot: 0.0
  kp_beta: 40000.0
  ki_beta: 0.0
  deadband_psi_dot: 0.03
  deadband_beta: 0.01
  integrator_limit: 2000.0
  cut_gain: 500.0
  cut_max: 95.0
