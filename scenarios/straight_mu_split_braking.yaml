# yaml-language-server: $schema=scenario.schema.json
# Braking on a mu-split: straight road, 100 km/h, the left wheels run onto ice (mu 0.15) 40 m down
# the road for the rest of the run (the right wheels stay on dry asphalt, mu 0.9), and the driver
# brakes hard (pedal 0.6) from t = 2 s to the stop. The higher brake force on the right yaws the
# car to the right; the ABS keeps the wheels turning and the driver (autopilot) steers against it.
# The classic ABS mu-split test (e.g. ECE R13-H Annex 6 "split friction"; here open-ended).
name: straight_mu_split_braking
description: straight road, 100 km/h, left wheels on ice from 40 m, hard braking from 2 s, IESP on
car:
  params_file: saloon.yaml
road: {condition: dry, mu: 0.9}
trajectory:
  start: {x: 0.0, y: 0.0, yaw: 0.0}
  segments:
    - {kind: straight, length: 400.0}
initial_speed: 27.7778        # 100 km/h
pedals:
  schedule: [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.3, 0.0, 0.6]]
events:
  - {type: friction_patch, position: 40.0, wheels: [FL, RL], mu: 0.15, length: 1000.0}
controller: iesp
end: {duration: 10.0, stop_below_speed: 0.5}
