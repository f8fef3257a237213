# Parameters of the `plant` node (ros2 run iesp_vehicle_sim plant --ros-args --params-file <this file>).
# Defaults as declared by the node; see the package README for each one's meaning and unit.
plant:
  ros__parameters:
    vehicle_params_file: ""          # empty here = the installed config/saloon.yaml (the node's default)
    road: dry                        # undamaged tyres' curves: dry, wet, snow, ice
    road_mu: 0.9                     # [1] peak friction of the undamaged tyres (the paper: 0.9)
    tyre_model: paper                # inflated tyre: paper | pacejka (iesp_vehicle_sim.tyre.TYRE_MODELS)
    integration_step: 0.001          # [s] fixed step of the car model
    control_period: 0.005            # [s] lockstep period T
    mode: lockstep                   # lockstep | realtime
    initial_speed: 0.0               # [m/s]
    initial_x: 0.0                   # [m]
    initial_y: 0.0                   # [m]
    initial_yaw: 0.0                 # [rad]
    steering_ratio: 16.0             # [1] hand-wheel / road-wheel angle
    command_timeout: 2.0             # [s] wall time per period before the fail-safe
    failsafe_release_after: 0.5      # [s] simulated time a missing command is held before release
    max_sim_time: 0.0                # [s] 0 = run until shut down
    expected_subscribers: ["/vehicle/imu=1", "/vehicle/wheel_speeds=1", "/vehicle/steering=1"]
    max_engine_torque: -1.0          # [N m] < 0: the car file's value (the paper varies it)
    wait_for_events: false           # lockstep start: wait for the scenario's events (/scenario/events)
    noise_seed: 0
    noise.yaw_rate_std: 0.0          # [rad/s]
    noise.yaw_rate_bias: 0.0         # [rad/s]
    noise.accel_std: 0.0             # [m/s^2]
    noise.ax_bias: 0.0               # [m/s^2]
    noise.ay_bias: 0.0               # [m/s^2]
    noise.wheel_speed_std: 0.0       # [rad/s]
    noise.steering_std: 0.0          # [rad]
