# yaml-language-server: $schema=scenario.schema.json
# Straight road, 95 km/h, rear-right burst at t = 3 s (mu_burst 0.05, 3 s deflation), then the
# stop-aside manoeuvre as data: the driver brakes gently from t = 4 s (pedal schedule) and the
# required path pulls over to the shoulder, 3 m to the RIGHT, by four clothoids over 100 m starting
# 110 m down the road (reached at about t = 4.2 s). t = 0 at the start of the path.
name: straight_rr_burst_stop_aside
description: straight road, 95 km/h, RR burst at 3 s, brake and pull over 3 m right, IESP on
car:
  params_file: saloon.yaml
road: {condition: dry, mu: 0.9}
trajectory:
  start: {x: 0.0, y: 0.0, yaw: 0.0}
  segments:
    - {kind: straight, length: 110.0}
    - {kind: lateral_shift, length: 100.0, offset: -3.0}
    - {kind: straight, length: 300.0}
initial_speed: 26.3889        # 95 km/h
pedals:
  speed_holder: {speed: 26.3889, until: 3.0, after: schedule}
  schedule: [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [5.0, 0.0, 0.25]]
burst: {wheel: RR, time: 3.0, deflation_duration: 3.0, mu_long_burst: 0.05, mu_trasv_burst: 0.05}
controller: iesp
end: {duration: 20.0, stop_below_speed: 0.5}
seed: 0
integration_step: 0.001
control_period: 0.005
