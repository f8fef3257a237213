# yaml-language-server: $schema=scenario.schema.json
# One run of the FMVSS 126 sine with dwell: the steering robot (not the autopilot) turns the wheel
# 0.7 Hz, 150 deg at the hand wheel, first to the left, with 500 ms of dwell at the second peak;
# the car is held at 80 km/h by the speed holder until the start of steer at 1 s, then coasts. The
# straight path is only the metrics' reference (the robot does not follow it). The whole series and
# its scoring: scripts/iesp-maneuver fmvss126.
name: sine_with_dwell_80kmh_iesp
description: "FMVSS 126 sine with dwell, 150 deg, first steer left, 80 km/h coasting, IESP"
car:
  params_file: saloon.yaml
road:
  condition: dry
  mu: 0.9
trajectory:
  segments:
    - {kind: straight, length: 500.0}
initial_speed: 22.2222
driver:
  kind: steering_robot
  pedals: coast
  profile:
    kind: sine_with_dwell
    start: 1.0
    amplitude_deg: 150.0
    frequency: 0.7
    dwell: 0.5
    direction: left
controller: iesp
end:
  duration: 5.2
