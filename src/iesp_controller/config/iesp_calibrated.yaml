# The shipped calibration of the 'iesp' controller (issue 17): the output of
#   scripts/iesp-calibrate campaigns/calibration/iesp.yaml --out runs/calibration/iesp
# copied unchanged below these six lines (its provenance header follows; runs/ is not kept: the
# report, provenance.json and convergence plot are in campaigns/results/calibration/iesp/). Every block;
# merged over the hand files by the controller's default_config_files. The values are documented in
# the hand files (iesp.yaml, linear_esc.yaml) and in ../README.md, Parameters.
# iesp calibration written by iesp-calibrate (iesp_tools 0.1.0) on 2026-12-25T09:44:51+0000
# code e3592a9a4cb2d897b56e5b1a1010d32fadb927ce5e6a542697ebf96355cf8315
# config /work/main/campaigns/calibration/iesp.yaml (sha256 271dbac3447494fd8d14809fed047436e09c3b9076ed394d9335663462b1b830)
# training /work/main/campaigns/training.yaml (sha256 9543a2a112d5dfdd30e42fc8e186693f14d5d07301665ef4fbd93e7c2821afd0; 60 scenarios)
# constraints (passive, sine with dwell): bend100_no_burst, swd_iesp_104.5deg_left, swd_iesp_104.5deg_right, swd_iesp_135.8deg_left, swd_iesp_135.8deg_right
# cost: mean_i c_i + w_constraint * violations; c_i = w_spin spin + w_departure departure + w_departure_m min(max_departure, departure_cap) + w_error min(e / max(e_none, error_floor), ratio_cap) + w_speed max(0, v_end_none - v_end) / v0
# weights: {"spin": 100.0, "departure": 10.0, "departure_m": 2.0, "departure_cap": 10.0, "error": 1.0, "error_floor": 0.1, "ratio_cap": 10.0, "speed": 0.5, "constraint": 1000.0, "invalid": 1000000.0}
# sampler cmaes, seed 0, 150 trials; best cost 5.47234 (trial 139), hand calibration 15.5173
# tuned: activation.beta_err = 0.0209871, activation.psi_dot_err = 0.0210325, activation.limit = 0.165094, activation.fault_scale = 0.595014, *fuzzy.delta_m_yaw.inputs.BetaErr.terms = 0.373779, *fuzzy.delta_m_yaw.inputs.PsidotErr.terms = 0.576105, *fuzzy.engine_torque_cut.inputs.Limit.terms = 1.30389, *fuzzy.delta_m_yaw.output.terms = 1.76095, *fuzzy.engine_torque_cut.output.constants = 0.829075, control.delta_m_yaw_max = 6439.92, reference.mu_y_max = 0.773529, reference.mu_y_max_fault = 0.676899, estimator.fault_c_scale = 0.710516
# load: controller config_file (graph) or controllers.calibration('iesp', this)
vehicle: {mass: 1500.0, lf: 1.084, lr: 1.625, track_front: 1.552, track_rear: 1.551, h_g: 0.55, wheel_radius: 0.31, k_roll_ratio: 1.705,
  cornering_stiffness_rear: 108000.0}
reference: {k_us: 0.0012, k_ps: 0.0055, mu_y_max: 0.7735291953255226, v_min: 3.0, mu_y_max_fault: 0.6768988399409841}
estimator: {tau_linear: 0.7, tau_nonlinear: 3.0, ay_linear: 6.0, disagreement: 0.05, beta_max: 1.0, accel_tolerance: 0.5,
  accel_select: 0.5, roll_gain: 0.095, fault_c_scale: 0.7105155786965383, wheel_outlier: 0.3}
control: {dt_nominal: 0.005, delta_m_yaw_max: 6439.918001289451}
activation: {beta_err: 0.020987079064118494, psi_dot_err: 0.021032520254272685, limit: 0.16509427723685177, fault_scale: 0.5950137914784768}
fuzzy:
  delta_m_yaw:
    type: mamdani
    inputs:
      BetaErr:
        universe: [-0.07475578466229875, 0.07475578466229875, 401]
        terms:
          NB: [trap, -0.07475578466229875, -0.07475578466229875, -0.0299023138649195, -0.011213367699344813]
          NS: [tri, -0.0299023138649195, -0.011213367699344813, 0.0]
          Z: [tri, -0.011213367699344813, 0.0, 0.011213367699344813]
          PS: [tri, 0.0, 0.011213367699344813, 0.0299023138649195]
          PB: [trap, 0.011213367699344813, 0.0299023138649195, 0.07475578466229875, 0.07475578466229875]
      PsidotErr:
        universe: [-0.576105268977022, 0.576105268977022, 401]
        terms:
          NB: [trap, -0.576105268977022, -0.576105268977022, -0.1440263172442555, -0.04608842151816176]
          NS: [tri, -0.1440263172442555, -0.04608842151816176, 0.0]
          Z: [tri, -0.04608842151816176, 0.0, 0.04608842151816176]
          PS: [tri, 0.0, 0.04608842151816176, 0.1440263172442555]
          PB: [trap, 0.04608842151816176, 0.1440263172442555, 0.576105268977022, 0.576105268977022]
    output:
      name: DeltaMyaw
      universe: [-8804.743489589477, 8804.743489589477, 1001]
      defuzzify: centroid
      safe_value: 0.0
      terms:
        N4: [tri, -11005.929361986846, -8804.743489589477, -6603.557617192107]
        N3: [tri, -8804.743489589477, -6603.557617192107, -4402.371744794738]
        N2: [tri, -6603.557617192107, -4402.371744794738, -2201.185872397369]
        N1: [tri, -4402.371744794738, -2201.185872397369, 0.0]
        Z: [tri, -2201.185872397369, 0.0, 2201.185872397369]
        P1: [tri, 0.0, 2201.185872397369, 4402.371744794738]
        P2: [tri, 2201.185872397369, 4402.371744794738, 6603.557617192107]
        P3: [tri, 4402.371744794738, 6603.557617192107, 8804.743489589477]
        P4: [tri, 6603.557617192107, 8804.743489589477, 11005.929361986846]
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
        universe: [-0.6519445190757494, 0.6519445190757494, 201]
        terms:
          N: [trap, -0.6519445190757494, -0.6519445190757494, 0.0, 0.06519445190757493]
          S: [tri, 0.0, 0.06519445190757493, 0.15646668457817983]
          M: [tri, 0.06519445190757493, 0.15646668457817983, 0.26077780763029973]
          B: [trap, 0.15646668457817983, 0.26077780763029973, 0.6519445190757494, 0.6519445190757494]
    output:
      name: EngineTorqueCut
      safe_value: 0.0
      constants: {Z: 0.0, S: 24.87226219692134, M: 49.74452439384268, B: 78.76216362358424}
    rules:
    - [N, Z]
    - [S, S]
    - [M, M]
    - [B, B]
fault_detector: {over_read: 0.02, over_read_driven: 0.12, over_read_max: 0.25, under_read: 0.3, tau: 0.2, confirm: 0.1, ax_max: 2.5,
  v_min: 5.0, v_clear: 0.5, brake_gate: 250.0}
