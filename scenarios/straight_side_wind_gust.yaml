# yaml-language-server: $schema=scenario.schema.json
# A side-wind gust on a straight road at 120 km/h: from t = 2 s a wind from the right pushes the car
# to the LEFT with 1.5 kN at its centre of gravity and turns its nose left with 0.9 kN m (the centre
# of pressure 0.6 m ahead of the centre of gravity), rising and falling over 0.3 s, 2 s in all
# (the gust of a crosswind test such as ISO 12021's wind generator; the figures are a saloon's
# order of magnitude, not a measured car). The driver (autopilot) holds the lane; no burst.
# Found with it: the paper's fixed-gain fuzzy autopilot kept steering in a limit cycle after the
# gust (about 1.6 Hz, yaw rate +-18 deg/s at 120 km/h), with or without a stability controller.
# With the speed-scheduled driver (issue 17) the car is displaced downwind by 0.27 m (was 0.07 m:
# the driver is softer at 120 km/h) and the yaw rate is below 0.001 deg/s 6 s after the gust.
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
