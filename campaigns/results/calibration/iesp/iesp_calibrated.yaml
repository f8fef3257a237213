# iesp calibration written by iesp-calibrate (iesp_tools 0.1.0) on 2026-12-15T10:15:12+0000
# code 996f8385ee851717f76256209843f8622bf4975aa96173c7c89ca48c8b94e049
# config /work/main/campaigns/calibration/iesp.yaml (sha256 9f000ec4ae5ba05e8b4d855bd47be3bf3be34347b145e22711d47e4ebfaf648b)
# training /work/main/campaigns/training.yaml (sha256 a81484c74ac606056b59bd84962c0aec976eb8c859f077162b3c161f94c2cc6c; 36 scenarios)
# constraints (passive): bend100_no_burst
# cost: mean_i c_i + w_constraint * violations; c_i = w_spin spin + w_departure departure + w_departure_m min(max_departure, departure_cap) + w_error min(e / max(e_none, error_floor), ratio_cap) + w_speed max(0, v_end_none - v_end) / v0
# weights: {"spin": 100.0, "departure": 10.0, "departure_m": 2.0, "departure_cap": 10.0, "error": 1.0, "error_floor": 0.1, "ratio_cap": 10.0, "speed": 0.5, "constraint": 1000.0, "invalid": 1000000.0}
# sampler cmaes, seed 0, 150 trials; best cost 1.01141 (trial 143), hand calibration 8.15573
# tuned: activation.beta_err = 0.0240569, activation.psi_dot_err = 0.013803, activation.limit = 0.0941054, activation.fault_scale = 0.67053, *fuzzy.delta_m_yaw.inputs.BetaErr.terms = 1.91854, *fuzzy.delta_m_yaw.inputs.PsidotErr.terms = 0.377008, *fuzzy.engine_torque_cut.inputs.Limit.terms = 0.664977, *fuzzy.delta_m_yaw.output.terms = 1.62407, *fuzzy.engine_torque_cut.output.constants = 0.640736, control.delta_m_yaw_max = 8389.33, reference.mu_y_max = 0.838597, reference.mu_y_max_fault = 0.781848, estimator.fault_c_scale = 0.952079
# load: controller config_file (graph) or controllers.calibration('iesp', this)
vehicle: {mass: 1500.0, lf: 1.084, lr: 1.625, track_front: 1.552, track_rear: 1.551, h_g: 0.55, wheel_radius: 0.31, k_roll_ratio: 1.705,
  cornering_stiffness_rear: 108000.0}
reference: {k_us: 0.0012, k_ps: 0.0055, mu_y_max: 0.8385969325147442, v_min: 3.0, mu_y_max_fault: 0.7818479528694112}
estimator: {tau_linear: 0.7, tau_nonlinear: 3.0, ay_linear: 6.0, disagreement: 0.05, beta_max: 1.0, accel_tolerance: 0.5,
  accel_select: 0.5, roll_gain: 0.095, fault_c_scale: 0.9520789400607172, wheel_outlier: 0.3}
control: {dt_nominal: 0.005, delta_m_yaw_max: 8389.327895897091}
activation: {beta_err: 0.024056879165691658, psi_dot_err: 0.013802993056852808, limit: 0.09410536296123402, fault_scale: 0.670529657612565}
fuzzy:
  delta_m_yaw:
    type: mamdani
    inputs:
      BetaErr:
        universe: [-0.38370713666024286, 0.38370713666024286, 401]
        terms:
          NB: [trap, -0.38370713666024286, -0.38370713666024286, -0.15348285466409714, -0.057556070499036424]
          NS: [tri, -0.15348285466409714, -0.057556070499036424, 0.0]
          Z: [tri, -0.057556070499036424, 0.0, 0.057556070499036424]
          PS: [tri, 0.0, 0.057556070499036424, 0.15348285466409714]
          PB: [trap, 0.057556070499036424, 0.15348285466409714, 0.38370713666024286, 0.38370713666024286]
      PsidotErr:
        universe: [-0.37700831262259216, 0.37700831262259216, 401]
        terms:
          NB: [trap, -0.37700831262259216, -0.37700831262259216, -0.09425207815564804, -0.030160665009807373]
          NS: [tri, -0.09425207815564804, -0.030160665009807373, 0.0]
          Z: [tri, -0.030160665009807373, 0.0, 0.030160665009807373]
          PS: [tri, 0.0, 0.030160665009807373, 0.09425207815564804]
          PB: [trap, 0.030160665009807373, 0.09425207815564804, 0.37700831262259216, 0.37700831262259216]
    output:
      name: DeltaMyaw
      universe: [-8120.37323600182, 8120.37323600182, 1001]
      defuzzify: centroid
      safe_value: 0.0
      terms:
        N4: [tri, -10150.466545002275, -8120.37323600182, -6090.279927001365]
        N3: [tri, -8120.37323600182, -6090.279927001365, -4060.18661800091]
        N2: [tri, -6090.279927001365, -4060.18661800091, -2030.093309000455]
        N1: [tri, -4060.18661800091, -2030.093309000455, 0.0]
        Z: [tri, -2030.093309000455, 0.0, 2030.093309000455]
        P1: [tri, 0.0, 2030.093309000455, 4060.18661800091]
        P2: [tri, 2030.093309000455, 4060.18661800091, 6090.279927001365]
        P3: [tri, 4060.18661800091, 6090.279927001365, 8120.37323600182]
        P4: [tri, 6090.279927001365, 8120.37323600182, 10150.466545002275]
    rules:
    - [NB, NB, N2]
    - [NB, NS, N3]
    - [NB, Z, N4]
    - [NB, PS, N4]
    - [NB, PB, N4]
    - [NS, NB, N1]
    - [NS, NS, N1]
    - [NS, Z, N2]
    - [NS, PS, N3]
    - [NS, PB, N4]
    - [Z, NB, P3]
    - [Z, NS, P1]
    - [Z, Z, Z]
    - [Z, PS, N1]
    - [Z, PB, N3]
    - [PS, NB, P4]
    - [PS, NS, P3]
    - [PS, Z, P2]
    - [PS, PS, P1]
    - [PS, PB, P1]
    - [PB, NB, P4]
    - [PB, NS, P4]
    - [PB, Z, P4]
    - [PB, PS, P3]
    - [PB, PB, P2]
  engine_torque_cut:
    type: sugeno
    inputs:
      Limit:
        universe: [-0.33248870770701916, 0.33248870770701916, 201]
        terms:
          N: [trap, -0.33248870770701916, -0.33248870770701916, 0.0, 0.03324887077070192]
          S: [tri, 0.0, 0.03324887077070192, 0.0797972898496846]
          M: [tri, 0.03324887077070192, 0.0797972898496846, 0.13299548308280768]
          B: [trap, 0.0797972898496846, 0.13299548308280768, 0.33248870770701916, 0.33248870770701916]
    output:
      name: EngineTorqueCut
      safe_value: 0.0
      constants: {Z: 0.0, S: 19.222075799683864, M: 38.44415159936773, B: 60.8699066989989}
    rules:
    - [N, Z]
    - [S, S]
    - [M, M]
    - [B, B]
fault_detector: {over_read: 0.02, over_read_driven: 0.12, over_read_max: 0.25, under_read: 0.3, tau: 0.2, confirm: 0.1, ax_max: 2.5,
  v_min: 5.0, v_clear: 0.5, brake_gate: 250.0}
