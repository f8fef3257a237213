# yaml-language-server: $schema=scenario.schema.json
# Autopilot alone on the paper's bend (100 m RIGHT bend, 95 km/h, undamaged tyres mu 0.9): no burst,
# no stability control. t = 0 at the beginning of the bend (start of the 80 m clothoid entry).
name: bend100_no_burst
description: "100 m right bend, 95 km/h, no burst, controller none: the autopilot alone"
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
  speed_holder: {speed: 26.3889}
burst: null
controller: none
end: {duration: 20.0}
seed: 0
integration_step: 0.001
control_period: 0.005
