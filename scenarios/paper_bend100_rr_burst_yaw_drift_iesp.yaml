# yaml-language-server: $schema=scenario.schema.json
# The paper's example (paper_bend100_rr_burst_iesp.yaml: 100 m RIGHT bend at 95 km/h, rear-right
# burst at 6 s, mu_burst 0.05, IESP on) with a drifting yaw-rate sensor: from t = 5 s (1 s before
# the burst, in steady cornering) the measured yaw rate gains 0.02 rad/s every second (1.15 deg/s
# per s, a fast thermal drift), for 10 s, then reads true again. The drift is in the plant's sensor
# model: the controller and the ABS see it on /vehicle/imu as they would from a real sensor; the
# ground truth and the scores do not. Without a plausibility monitor (issue 21, item 2) the IESP
# believes the sensor: it leaves the lane (10.3 s) and the car spins (15.2 s), where the clean run
# (paper_bend100_rr_burst_iesp.yaml) holds the path within 0.22 m; a drift of 0.005 rad/s per s
# stays within 0.22 m, 0.01 within 0.65 m (in-process runs).
name: paper_bend100_rr_burst_yaw_drift_iesp
description: 100 m right bend, 95 km/h, RR burst at 6 s, yaw-rate sensor drifting 0.02 rad/s per s from 5 s for 10 s, IESP on
car:
  params_file: saloon.yaml
road: {condition: dry, mu: 0.9}
trajectory:
  start: {x: 0.0, y: 0.0, yaw: 0.0}
  segments:
    - {kind: clothoid, length: 80.0, curvature_start: 0.0, curvature_end: -0.01}
    - {kind: arc, length: 560.0, radius: -100.0}
    - {kind: clothoid, length: 40.0, curvature_start: -0.01, curvature_end: 0.0}
    - {kind: straight, length: 300.0}
initial_speed: 26.3889        # 95 km/h
pedals:
  speed_holder: {speed: 26.3889, until: 6.0, after: hold}
burst: {wheel: RR, time: 6.0, deflation_duration: 3.0, mu_long_burst: 0.05, mu_trasv_burst: 0.05}
events:
  - {type: sensor_drift, time: 5.0, sensor: yaw_rate, rate: 0.02, duration: 10.0}
controller: iesp
end: {duration: 20.0}
seed: 0
integration_step: 0.001
control_period: 0.005
