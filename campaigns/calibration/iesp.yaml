# iesp-calibrate: the paper's fuzzy IESP on the training set (issue 17 item 3). The same training
# set, constraint, cost, budget, sampler and seed as calibration/linear.yaml (item 5: the fair
# baseline); the shared pipeline's parameters (reference, estimator, fault detector, saturation)
# are tuned in both. Paths: dotted into the merged calibration (src/iesp_controller/config/iesp.yaml).
#   scripts/iesp-calibrate campaigns/calibration/iesp.yaml --out runs/calibration/iesp
controller: iesp
# the search starts from the hand calibration (the documented files), not from the shipped one (which
# is this calibration's own output, config/*_calibrated.yaml): so the command reproduces it
base: [../../src/iesp_controller/config/iesp.yaml]
training: ../training.yaml
constraints:
  passive: [../../scenarios/bend100_no_burst.yaml]   # no burst, 0.71 g: the IESP must not act
  # FMVSS 126 (issue 18): both directions at 5A and 6.5A, A = 20.9 deg (the saloon's slowly
  # increasing steer without control, campaigns/results/maneuvers/report.md): a failed run is a violation
  sine_with_dwell: {car: saloon.yaml, A_deg: 20.9, amplitudes: [5.0, 6.5]}
parameters:
  # activation dead bands (rad, rad/s) and their multiplier once a fault is latched
  - {path: activation.beta_err, low: 0.0, high: 0.04}
  - {path: activation.psi_dot_err, low: 0.01, high: 0.1}
  - {path: activation.limit, low: 0.02, high: 0.3}
  - {path: activation.fault_scale, low: 0.0, high: 1.0}
  # fuzzy input scaling: every breakpoint and the universe of BetaErr / PsidotErr / Limit
  - path: [fuzzy.delta_m_yaw.inputs.BetaErr.terms, fuzzy.delta_m_yaw.inputs.BetaErr.universe.0,
           fuzzy.delta_m_yaw.inputs.BetaErr.universe.1]
    scale: true
    low: 0.3
    high: 3.0
    log: true
  - path: [fuzzy.delta_m_yaw.inputs.PsidotErr.terms, fuzzy.delta_m_yaw.inputs.PsidotErr.universe.0,
           fuzzy.delta_m_yaw.inputs.PsidotErr.universe.1]
    scale: true
    low: 0.3
    high: 3.0
    log: true
  - path: [fuzzy.engine_torque_cut.inputs.Limit.terms, fuzzy.engine_torque_cut.inputs.Limit.universe.0,
           fuzzy.engine_torque_cut.inputs.Limit.universe.1]
    scale: true
    low: 0.3
    high: 3.0
    log: true
  # fuzzy output scaling: the DeltaMyaw terms and universe, the torque-cut constants (B 95 % at 1)
  - path: [fuzzy.delta_m_yaw.output.terms, fuzzy.delta_m_yaw.output.universe.0, fuzzy.delta_m_yaw.output.universe.1]
    scale: true
    low: 0.5
    high: 2.0
    log: true
  - {path: fuzzy.engine_torque_cut.output.constants, scale: true, low: 0.2, high: 1.05}
  # shared pipeline (the same in linear.yaml)
  - {path: control.delta_m_yaw_max, low: 2500.0, high: 10000.0, log: true}   # N m, dispenser saturation
  - {path: reference.mu_y_max, low: 0.55, high: 0.9}
  - {path: reference.mu_y_max_fault, low: 0.3, high: 0.8}
  - {path: estimator.fault_c_scale, low: 0.2, high: 1.0}
  # fault_detector.over_read is NOT tuned (it was in the first calibration, 2026-12-15): the training
  # set's deflations all take the paper's 3 s, so how soon a burst is seen costs nothing there and
  # CMA-ES drifted the threshold to 0.054, which then hid the validation set's 1 s blowouts on the
  # 75 m bend until the car spun (with the hand value 0.02 the same calibration holds them). It stays
  # at the value set from the sound car's margin (config/iesp.yaml). Seen on the validation set:
  # this choice used what the validation set showed (stated in campaigns/results/calibration/README.md).
budget: 150   # complete trials: 60 training runs + 1 passive + 4 sine-with-dwell each (README for the time)
sampler: cmaes
seed: 0
workers: 2
study: iesp
