# yaml-language-server: $schema=scenario.schema.json
# The paper's example (section 5, Figures 13-15): RIGHT bend of radius 100 m at 95 km/h, rear-right
# tyre burst 6 s from the beginning of the bend, mu_long_burst = mu_trasv_burst = 0.05, complete
# deflation in 3 s, undamaged tyres mu 0.9. IESP off.
# t = 0 is the beginning of the bend: the car starts (straight-line steady state) at the start of a
# 80 m clothoid entry (curvature 0 -> -1/100), then the 100 m arc; the burst at t = 6 s is about
# 4.5 s into the arc, in steady cornering at 0.71 g.
# Pedals (not the pilot's job in the paper): a speed holder keeps 95 km/h until the burst, then the
# throttle is held where it was (the driver keeps his foot still).
name: paper_bend100_rr_burst_none
description: 100 m right bend, 95 km/h, RR burst at 6 s, mu_burst 0.05, IESP off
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
controller: none
end: {duration: 20.0}
seed: 0
integration_step: 0.001
control_period: 0.005
