# iesp calibration written by iesp-calibrate (iesp_tools 0.1.0) on 2026-12-15T07:38:15+0000
# code 7e8f32ef03d3f466e9bac86963480c56c9e25cb91210acc637942d1142d2777a
# config /work/main/campaigns/calibration/iesp.yaml (sha256 31d4ed638c4b3bd4e457e009dc10f25470fb255524315b30b7e710e6809e9234)
# training /work/main/campaigns/training.yaml (sha256 a81484c74ac606056b59bd84962c0aec976eb8c859f077162b3c161f94c2cc6c; 36 scenarios)
# constraints (passive): bend100_no_burst
# cost: mean_i c_i + w_constraint * violations; c_i = w_spin spin + w_departure departure + w_departure_m min(max_departure, departure_cap) + w_error min(e / max(e_none, error_floor), ratio_cap) + w_speed max(0, v_end_none - v_end) / v0
# weights: {"spin": 100.0, "departure": 10.0, "departure_m": 2.0, "departure_cap": 10.0, "error": 1.0, "error_floor": 0.1, "ratio_cap": 10.0, "speed": 0.5, "constraint": 1000.0, "invalid": 1000000.0}
# sampler cmaes, seed 0, 120 trials; best cost 1.86358 (trial 93), hand calibration 9.22292
# tuned: activation.beta_err = 0.027404, activation.psi_dot_err = 0.0112946, activation.limit = 0.233063, activation.fault_scale = 0.631931, *fuzzy.delta_m_yaw.inputs.BetaErr.terms = 1.14604, *fuzzy.delta_m_yaw.inputs.PsidotErr.terms = 0.371991, *fuzzy.engine_torque_cut.inputs.Limit.terms = 1.99481, *fuzzy.delta_m_yaw.output.terms = 1.79014, *fuzzy.engine_torque_cut.output.constants = 0.626032, control.delta_m_yaw_max = 6603.2, reference.mu_y_max = 0.762809, reference.mu_y_max_fault = 0.670201, estimator.fault_c_scale = 0.59268, fault_detector.over_read = 0.0544541
# load: controller config_file (graph) or controllers.calibration('iesp', this)
vehicle: {mass: 1500.0, lf: 1.084, lr: 1.625, track_front: 1.552, track_rear: 1.551, h_g: 0.55, wheel_radius: 0.31, k_roll_ratio: 1.705,
  cornering_stiffness_rear: 108000.0}
reference: {k_us: 0.0012, k_ps: 0.0055, mu_y_max: 0.762808952602231, v_min: 3.0, mu_y_max_fault: 0.6702005556716784}
estimator: {tau_linear: 0.7, tau_nonlinear: 3.0, ay_linear: 6.0, disagreement: 0.05, beta_max: 1.0, accel_tolerance: 0.5,
  accel_select: 0.5, roll_gain: 0.095, fault_c_scale: 0.592679763004508, wheel_outlier: 0.3}
control: {dt_nominal: 0.005, delta_m_yaw_max: 6603.203143073087}
activation: {beta_err: 0.027403993625894484, psi_dot_err: 0.011294571754492772, limit: 0.23306349126490905, fault_scale: 0.6319313742730991}
fuzzy:
  delta_m_yaw:
    type: mamdani
    inputs:
      BetaErr:
        universe: [-0.22920867087643934, 0.22920867087643934, 401]
        terms:
          NB: [trap, -0.22920867087643934, -0.22920867087643934, -0.09168346835057573, -0.0343813006314659]
          NS: [tri, -0.09168346835057573, -0.0343813006314659, 0.0]
          Z: [tri, -0.0343813006314659, 0.0, 0.0343813006314659]
          PS: [tri, 0.0, 0.0343813006314659, 0.09168346835057573]
          PB: [trap, 0.0343813006314659, 0.09168346835057573, 0.22920867087643934, 0.22920867087643934]
      PsidotErr:
        universe: [-0.37199140207460296, 0.37199140207460296, 401]
        terms:
          NB: [trap, -0.37199140207460296, -0.37199140207460296, -0.09299785051865074, -0.02975931216596824]
          NS: [tri, -0.09299785051865074, -0.02975931216596824, 0.0]
          Z: [tri, -0.02975931216596824, 0.0, 0.02975931216596824]
          PS: [tri, 0.0, 0.02975931216596824, 0.09299785051865074]
          PB: [trap, 0.02975931216596824, 0.09299785051865074, 0.37199140207460296, 0.37199140207460296]
    output:
      name: DeltaMyaw
      universe: [-8950.69034871021, 8950.69034871021, 1001]
      defuzzify: centroid
      safe_value: 0.0
      terms:
        N4: [tri, -11188.362935887764, -8950.69034871021, -6713.017761532658]
        N3: [tri, -8950.69034871021, -6713.017761532658, -4475.345174355105]
        N2: [tri, -6713.017761532658, -4475.345174355105, -2237.6725871775525]
        N1: [tri, -4475.345174355105, -2237.6725871775525, 0.0]
        Z: [tri, -2237.6725871775525, 0.0, 2237.6725871775525]
        P1: [tri, 0.0, 2237.6725871775525, 4475.345174355105]
        P2: [tri, 2237.6725871775525, 4475.345174355105, 6713.017761532658]
        P3: [tri, 4475.345174355105, 6713.017761532658, 8950.69034871021]
        P4: [tri, 6713.017761532658, 8950.69034871021, 11188.362935887764]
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
        universe: [-0.997404116133068, 0.997404116133068, 201]
        terms:
          N: [trap, -0.997404116133068, -0.997404116133068, 0.0, 0.09974041161330681]
          S: [tri, 0.0, 0.09974041161330681, 0.23937698787193631]
          M: [tri, 0.09974041161330681, 0.23937698787193631, 0.39896164645322724]
          B: [trap, 0.23937698787193631, 0.39896164645322724, 0.997404116133068, 0.997404116133068]
    output:
      name: EngineTorqueCut
      safe_value: 0.0
      constants: {Z: 0.0, S: 18.780945430834358, M: 37.561890861668715, B: 59.4729938643088}
    rules:
    - [N, Z]
    - [S, S]
    - [M, M]
    - [B, B]
fault_detector: {over_read: 0.054454074379274825, over_read_driven: 0.12, over_read_max: 0.25, under_read: 0.3, tau: 0.2,
  confirm: 0.1, ax_max: 2.5, v_min: 5.0, v_clear: 0.5, brake_gate: 250.0}
