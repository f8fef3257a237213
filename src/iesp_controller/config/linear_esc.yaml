# Linear ESC baseline gains (vehicle, reference and estimator from iesp.yaml).
linear_esc:
  kp_psi_dot: 12000.0     # N m per rad/s of yaw-rate error
  ki_psi_dot: 20000.0     # N m per rad (integral of the yaw-rate error)
  kd_psi_dot: 0.0         # N m per rad/s^2
  kp_beta: 40000.0        # N m per rad of slip-angle error
  ki_beta: 0.0            # N m per rad s
  deadband_psi_dot: 0.03  # rad/s
  deadband_beta: 0.01     # rad
  integrator_limit: 2000.0  # N m
  cut_gain: 500.0         # % per rad/s of Limit (eq. 17)
  cut_max: 95.0           # %
