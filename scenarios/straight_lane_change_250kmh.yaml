# yaml-language-server: $schema=scenario.schema.json
# The driver alone (no burst, no stability controller) changes lane at 250 km/h: 1 s of straight,
# a 3.5 m lateral shift to the left over 174 m (2.5 s, four clothoids, 2.2 m/s^2 of lateral
# acceleration at most), then straight. The case the paper's fixed-gain driver could not hold (it
# diverged into a limit cycle); tests/unit/test_autopilot_stability.py runs it at 30-250 km/h.
#   python -m iesp_tools.inprocess scenarios/straight_lane_change_250kmh.yaml --plot lane_change.png
name: straight_lane_change_250kmh
description: straight road, 250 km/h, 3.5 m lane change to the left over 2.5 s, driver alone
car:
  params_file: saloon.yaml
road: {condition: dry, mu: 0.9}
trajectory:
  start: {x: 0.0, y: 0.0, yaw: 0.0}
  segments:
    - {kind: straight, length: 69.444}
    - {kind: lateral_shift, length: 173.611, offset: 3.5}
    - {kind: straight, length: 1000.0}
initial_speed: 69.4444        # 250 km/h
pedals:
  speed_holder: {speed: 69.4444}
controller: none
end: {duration: 12.0}
