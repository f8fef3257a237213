# iesp-calibrate: the linear ESC baseline (issue 17 item 5, the fair baseline): the same training
# set, constraint, cost, budget, sampler and seed as calibration/iesp.yaml, its own gains and the
# same shared-pipeline parameters. Paths: dotted into the merged calibration (iesp.yaml + linear_esc.yaml).
#   scripts/iesp-calibrate campaigns/calibration/linear.yaml --out runs/calibration/linear
controller: linear
# the search starts from the hand calibration (the documented files), not from the shipped one (which
# is this calibration's own output, config/*_calibrated.yaml): so the command reproduces it
base: [../../src/iesp_controller/config/iesp.yaml, ../../src/iesp_controller/config/linear_esc.yaml]
training: ../training.yaml
constraints:
  passive: [../../scenarios/bend100_no_burst.yaml]   # no burst, 0.71 g: the ESC must not act
  # FMVSS 126 (issue 18): both directions at 5A and 6.5A, A = 20.9 deg (the saloon's slowly
  # increasing steer without control, campaigns/results/maneuvers/report.md): a failed run is a violation
  sine_with_dwell: {car: saloon.yaml, A_deg: 20.9, amplitudes: [5.0, 6.5]}
parameters:
  - {path: linear_esc.kp_psi_dot, low: 1000.0, high: 60000.0, log: true}    # N m per rad/s
  - {path: linear_esc.ki_psi_dot, low: 1000.0, high: 100000.0, log: true}   # N m per rad
  - {path: linear_esc.kd_psi_dot, low: 0.0, high: 2000.0}                    # N m per rad/s^2
  - {path: linear_esc.kp_beta, low: 5000.0, high: 200000.0, log: true}      # N m per rad
  - {path: linear_esc.ki_beta, low: 0.0, high: 50000.0}                      # N m per rad s
  - {path: linear_esc.deadband_psi_dot, low: 0.01, high: 0.1}                # rad/s
  - {path: linear_esc.deadband_beta, low: 0.0, high: 0.04}                   # rad
  - {path: linear_esc.integrator_limit, low: 500.0, high: 5000.0}            # N m
  - {path: linear_esc.cut_gain, low: 0.0, high: 2000.0}                      # % per rad/s
  # shared pipeline (the same in iesp.yaml)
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
study: linear
