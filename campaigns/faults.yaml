# The fault campaign of issue 21: each sensor fault type (iesp_vehicle_sim/sensor_faults.py) on four
# sensors of the ESP cluster (yaw rate, lateral acceleration, the rear-left wheel speed, the
# road-wheel angle) x the no-burst 100 m bend and the headline burst (right bend at 95 km/h, RR,
# mu_burst 0.05) and the 130 km/h straight with and without the same burst x iesp, linear, none.
# Every fault starts at 4.0 s (in the bend: in the steady arc, 2 s before the burst; on the
# straight: 1 s after the burst, during the braking and the pull-over) and lasts 10 s.
# Magnitudes, each a plausible fault of its sensor: offset 0.05 rad/s (2.9 deg/s), 1.0 m/s^2,
# 4 rad/s (5 % of the wheel's 84 rad/s at 95 km/h), 0.02 rad (1.1 deg); drift 0.02 rad/s per s,
# 0.5 m/s^2 per s, 2 rad/s per s, 0.01 rad per s; stuck at the last value; gain 1.5 (the wheel
# speed 1.05: a wrong tyre size); noise 0.05 rad/s, 1.0 m/s^2, 2 rad/s, 0.01 rad (std); dropout:
# NaN in the message (the wheel speed: 0 rad/s, an open circuit). The first value is no fault (an
# offset of 0, bit-identical to no event): the false-alarm reference.
# No plausibility monitor exists yet (issue 21 item 2): this campaign measures what each fault does
# to each controller without one (the baseline the monitor is to improve on).
#   scripts/iesp-campaign run campaigns/faults.yaml --mode inprocess --workers 2
#   scripts/iesp-campaign report campaigns/results/faults
name: faults
description: sensor faults (6 types x 4 sensors) on the 100 m bend and the straight, with and without the RR burst
base: ../scenarios/paper_bend100_rr_burst_yaw_drift_iesp.yaml   # its events.0 is replaced by each fault
vary:
  trajectory: [bend100, straight]
  speed_kmh: {bend100: [95], straight: [130]}
  burst_wheel: [none, RR]
  mu_burst: [0.05]
  controller: [iesp, linear, none]
  events.0:
    - {type: sensor_offset, time: 4.0, sensor: yaw_rate, offset: 0.0, duration: 10.0}   # no fault (offset 0: the reference runs)
    - {type: sensor_offset, time: 4.0, sensor: yaw_rate, offset: 0.05, duration: 10.0}
    - {type: sensor_offset, time: 4.0, sensor: ay, offset: 1.0, duration: 10.0}
    - {type: sensor_offset, time: 4.0, sensor: wheel_speed_RL, offset: 4.0, duration: 10.0}
    - {type: sensor_offset, time: 4.0, sensor: steering_angle, offset: 0.02, duration: 10.0}
    - {type: sensor_drift, time: 4.0, sensor: yaw_rate, rate: 0.02, duration: 10.0}
    - {type: sensor_drift, time: 4.0, sensor: ay, rate: 0.5, duration: 10.0}
    - {type: sensor_drift, time: 4.0, sensor: wheel_speed_RL, rate: 2.0, duration: 10.0}
    - {type: sensor_drift, time: 4.0, sensor: steering_angle, rate: 0.01, duration: 10.0}
    - {type: sensor_stuck, time: 4.0, sensor: yaw_rate, duration: 10.0}
    - {type: sensor_stuck, time: 4.0, sensor: ay, duration: 10.0}
    - {type: sensor_stuck, time: 4.0, sensor: wheel_speed_RL, duration: 10.0}
    - {type: sensor_stuck, time: 4.0, sensor: steering_angle, duration: 10.0}
    - {type: sensor_gain, time: 4.0, sensor: yaw_rate, gain: 1.5, duration: 10.0}
    - {type: sensor_gain, time: 4.0, sensor: ay, gain: 1.5, duration: 10.0}
    - {type: sensor_gain, time: 4.0, sensor: wheel_speed_RL, gain: 1.05, duration: 10.0}
    - {type: sensor_gain, time: 4.0, sensor: steering_angle, gain: 1.5, duration: 10.0}
    - {type: sensor_noise, time: 4.0, sensor: yaw_rate, std: 0.05, duration: 10.0}
    - {type: sensor_noise, time: 4.0, sensor: ay, std: 1.0, duration: 10.0}
    - {type: sensor_noise, time: 4.0, sensor: wheel_speed_RL, std: 2.0, duration: 10.0}
    - {type: sensor_noise, time: 4.0, sensor: steering_angle, std: 0.01, duration: 10.0}
    - {type: sensor_dropout, time: 4.0, sensor: yaw_rate, reads: nan, duration: 10.0}
    - {type: sensor_dropout, time: 4.0, sensor: ay, reads: nan, duration: 10.0}
    - {type: sensor_dropout, time: 4.0, sensor: wheel_speed_RL, reads: zero, duration: 10.0}
    - {type: sensor_dropout, time: 4.0, sensor: steering_angle, reads: nan, duration: 10.0}
