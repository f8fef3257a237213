# yaml-language-server: $schema=scenario.schema.json
# A side-wind gust on a straight road at 120 km/h: from t = 2 s a wind from the right pushes the car
# to the LEFT with 1.5 kN at its centre of gravity and turns its nose left with 0.9 kN m (the centre
# of pressure 0.6 m ahead of the centre of gravity), rising and falling over 0.3 s, 2 s in all
# (the gust of a crosswind test such as ISO 12021's wind generator; the figures are a saloon's
# order of magnitude, not a measured car). The driver (autopilot) holds the lane; no burst.
# Known limit found with it: the car is displaced downwind (about 5 cm), but the fuzzy autopilot then
# keeps steering in a limit cycle (about 1.6 Hz, yaw rate +-18 deg/s at 120 km/h, +-5 deg/s at 100
# km/h) long after the gust, with or without a stability controller: the paper's driver model is
# tuned for the burst cases, not for a lateral disturbance on a straight.
name: straight_side_wind_gust
description: straight road, 120 km/h, 1.5 kN side-wind gust from the right at 2 s for 2 s, IESP on
car:
  params_file: saloon.yaml
road: {condition: dry, mu: 0.9}
trajectory:
  start: {x: 0.0, y: 0.0, yaw: 0.0}
  segments:
    - {kind: straight, length: 400.0}
initial_speed: 33.3333        # 120 km/h
pedals:
  speed_holder: {speed: 33.3333}
events:
  - {type: side_wind, time: 2.0, force: 1500.0, yaw_moment: 900.0, duration: 2.0, rise: 0.3}
controller: iesp
end: {duration: 8.0}
