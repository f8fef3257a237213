"""ROS 2 node ``plant``: the vehicle core behind the lockstep protocol (see ``lockstep.py``).

Only maps parameters and messages to the ROS-free cores (``model.Vehicle``, ``sensors.SensorModel``,
``lockstep.LockstepGate``); no physics here.
"""
from __future__ import annotations

import dataclasses
import math
import time
from typing import Annotated, Literal

from geometry_msgs.msg import Quaternion
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu

from iesp_common import limits
from iesp_common.config import config_file
from iesp_common.graph import BY_NAME, PLANT_GATED_TOPICS
from iesp_common.run_end import run_finished
from iesp_common.events import TIME, events_from
from iesp_common.ros import (CHAIN_QOS, LATCHED_QOS, STARTUP_TIMEOUT_DEFAULT, StartupWait, declare_parameters,
                             drop_qos_event_handlers, on_malformed, parse_counts, seconds_of, spin_node, stamp_of)
from iesp_common.ros import startup_timeout_type, subscription, take_alarms, unmatched
from iesp_common.schema import StrictModel, by_rule, integer, number, problem
from iesp_msgs.msg import (ActuatorCommand, DriverCommand, PlantStatus, ScenarioEvents, Steering, VehicleState,
                           WheelSpeeds)
from pydantic import AfterValidator, Field, model_validator
from rclpy.node import Node

from .lockstep import FAILSAFE_NONE, LockstepGate
from .model import Inputs, Vehicle
from .params import ROAD_CONDITIONS, load_vehicle_params
from .sensors import SensorModel, SensorNoise
from .tyre import DEFAULT_TYRE_MODEL, TYRE_MODELS, tyre_model_problem

SENSOR_TOPICS = PLANT_GATED_TOPICS   # the start gate counts their subscribers (iesp_common.graph)
#: the lockstep gate's inputs (LockstepGate.required) and their topics (as iesp_common.graph names them)
INPUT_TOPICS = {"driver": BY_NAME["/driver/command"].name, "actuators": BY_NAME["/abs/actuators"].name}
MAX_ROAD_WHEEL_ANGLE = limits.MAX_ROAD_WHEEL_ANGLE  # rad: beyond any car's steering lock; a larger command is refused
# the plant's own parameters (those a scenario sets too are in iesp_common.limits)
STEERING_RATIO = limits.STEERING_RATIO
COMMAND_TIMEOUT = limits.COMMAND_TIMEOUT
END_PERIODS = limits.Range(0, 10**9, "periods")
END_BELOW_SPEED = limits.Range(-1.0, limits.INITIAL_SPEED.hi, "m/s")
FAILSAFE_RELEASE_AFTER = limits.Range(0.0, 60.0, "s")
MAX_SIM_TIME = limits.Range(0.0, 1e6, "s")
NOISE_STD = limits.Range(0.0, math.inf)
NOISE_BIAS = limits.Range(-math.inf, math.inf)


def _torque_override(v):
    if v >= 0.0 and v not in limits.MAX_ENGINE_TORQUE:
        raise problem(f"must be in {limits.MAX_ENGINE_TORQUE.text()} (< 0: the car file's value)", v)
    return v


def _noise(what: str, unit: str, std: bool):
    return number(NOISE_STD if std else NOISE_BIAS, f"sensor noise: {what}", unit)


class PlantParameters(StrictModel):
    """The plant node's parameters; the bounds a scenario file sets too are the scenario schema's
    own (iesp_common.limits)."""
    vehicle_params_file: str = Field("", strict=True, description="car parameter YAML (empty: the installed "
                                     "config/saloon.yaml)")
    road: Literal[ROAD_CONDITIONS] = Field("dry", description="road condition of the undamaged tyres' curves")
    road_mu: number(limits.ROAD_MU, "peak friction of the undamaged tyres (the paper: 0.9)", "1") = 0.9
    tyre_model: Annotated[str, Field(strict=True), AfterValidator(by_rule(tyre_model_problem))] = Field(
        DEFAULT_TYRE_MODEL, description="inflated-tyre model: " + " or ".join(TYRE_MODELS)
        + " (iesp_vehicle_sim.tyre.TYRE_MODELS; the burst's deflated tyre is the same for all)")
    integration_step: number(limits.INTEGRATION_STEP, "fixed integration step of the car model") = 0.001
    control_period: number(limits.CONTROL_PERIOD, "lockstep period T: sensors out, commands in, every T") = 0.005
    mode: Literal["lockstep", "realtime"] = Field(
        "lockstep", description="'lockstep' (deterministic, waits for the ECUs) or 'realtime' (paced to the wall clock)")
    initial_speed: number(limits.INITIAL_SPEED, "initial forward speed, straight-line steady state") = 0.0
    initial_x: number(limits.INITIAL_POSITION, "initial GC position x in the map frame") = 0.0
    initial_y: number(limits.INITIAL_POSITION, "initial GC position y in the map frame") = 0.0
    initial_yaw: number(limits.INITIAL_YAW, "initial heading in the map frame") = 0.0
    steering_ratio: number(STEERING_RATIO, "hand-wheel angle / road-wheel angle, for /vehicle/steering", "1") = 16.0
    command_timeout: number(COMMAND_TIMEOUT, "lockstep: wall time to wait for a period's commands before the "
                            "fail-safe") = 2.0
    failsafe_release_after: number(FAILSAFE_RELEASE_AFTER, "simulated time a missing command is held before brakes "
                                   "and throttle are released") = 0.5
    startup_timeout: startup_timeout_type("the graph (every expected subscriber, the commands' publishers, "
                                     "the scenario's events)") = STARTUP_TIMEOUT_DEFAULT
    end_periods: integer(END_PERIODS, "lockstep and real time: the scenario's end after this many periods "
                         "(the scenario node's end condition, iesp_common.run_end): the plant publishes no sample "
                         "after it and holds until stopped, so a run's bag ends at the scenario's end; 0: none") = 0
    end_below_speed: number(END_BELOW_SPEED, "the scenario's speed-based end (from 0.5 s on, below this speed); "
                            "< 0: none", "m/s") = -1.0
    max_sim_time: number(MAX_SIM_TIME, "stop and exit after this simulated time (0: run until shut down)") = 0.0
    expected_subscribers: list[str] = Field(
        ["/vehicle/imu=1", "/vehicle/wheel_speeds=1", "/vehicle/steering=1"],
        description="lockstep start: wait until each topic has this many matched subscribers ('topic=count')")
    noise_seed: integer(limits.SEED, "seed of the sensor noise") = 0
    wait_for_events: bool = Field(False, strict=True, description="lockstep start (and real time, if set): wait "
                                  "until the scenario's events (/scenario/events, possibly none) have been received "
                                  "(set by the run scripts)")
    max_engine_torque: Annotated[float, Field(strict=True, allow_inf_nan=False),
                                 AfterValidator(_torque_override)] = Field(
        -1.0, description="engine maximum torque; < 0: the car file's value (the paper varies it) [N m]")
    noise_yaw_rate_std: _noise("yaw rate, standard deviation", "rad/s", True) = Field(0.0, alias="noise.yaw_rate_std")
    noise_yaw_rate_bias: _noise("yaw rate, bias", "rad/s", False) = Field(0.0, alias="noise.yaw_rate_bias")
    noise_accel_std: _noise("ax and ay, standard deviation", "m/s^2", True) = Field(0.0, alias="noise.accel_std")
    noise_ax_bias: _noise("ax, bias", "m/s^2", False) = Field(0.0, alias="noise.ax_bias")
    noise_ay_bias: _noise("ay, bias", "m/s^2", False) = Field(0.0, alias="noise.ay_bias")
    noise_wheel_speed_std: _noise("each wheel speed, standard deviation", "rad/s", True) = Field(
        0.0, alias="noise.wheel_speed_std")
    noise_steering_std: _noise("road-wheel angle, standard deviation", "rad", True) = Field(
        0.0, alias="noise.steering_std")

    @model_validator(mode="after")
    def _consistent(self):
        if not limits.is_whole_multiple(self.control_period, self.integration_step):
            raise problem(f"must be a whole multiple of integration_step = {self.integration_step}",
                          self.control_period, "control_period")
        return self


assert {f"noise.{f}" for f in SensorNoise.__dataclass_fields__} == \
    {f.alias for f in PlantParameters.model_fields.values() if f.alias}


class CommandError(ValueError):
    """A command message holds a NaN or out-of-range value (names topic, field and value)."""


def _check(topic, name, value, lo, hi):
    value = float(value)
    if not (math.isfinite(value) and lo <= value <= hi):
        raise CommandError(f"{topic}: field '{name}' = {value!r} is outside [{lo}, {hi}]")
    return value


def driver_command(msg: DriverCommand) -> dict:
    t = "/driver/command"
    return {"road_wheel_angle": _check(t, "road_wheel_angle", msg.road_wheel_angle, -MAX_ROAD_WHEEL_ANGLE, MAX_ROAD_WHEEL_ANGLE),
            "throttle": _check(t, "throttle", msg.throttle, 0.0, 1.0),
            "brake_pedal": _check(t, "brake_pedal", msg.brake_pedal, 0.0, 1.0),
            "clutch": _check(t, "clutch", msg.clutch, 0.0, 1.0)}


def actuator_command(msg: ActuatorCommand) -> dict:
    t = "/abs/actuators"
    return {"brake_torque": tuple(_check(t, f"brake_torque[{i}]", v, 0.0, math.inf) for i, v in enumerate(msg.brake_torque)),
            "throttle": _check(t, "throttle", msg.throttle, 0.0, 1.0)}


def quaternion(roll, pitch, yaw) -> Quaternion:
    """z-y-x Euler angles to a unit quaternion."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return Quaternion(w=cr * cp * cy + sr * sp * sy, x=sr * cp * cy - cr * sp * sy,
                      y=cr * sp * cy + sr * cp * sy, z=cr * cp * sy - sr * sp * cy)


class PlantNode(Node):
    def __init__(self):
        super().__init__("plant")
        p = self._read_parameters()
        self.T = p["control_period"]
        self.vehicle = Vehicle(p["vehicle"], road_mu=p["road_mu"], road=p["road"], dt=p["integration_step"],
                               tyre_model=p["tyre_model"])
        self.vehicle.reset(x=p["initial_x"], y=p["initial_y"], psi=p["initial_yaw"], speed=p["initial_speed"])
        self.sensor_model = SensorModel(p["noise"], seed=p["noise_seed"])
        self.max_sim_time = p["max_sim_time"]
        self.realtime = p["mode"] == "realtime"
        self.expected = p["expected_subscribers"]
        self.steering_ratio = p["steering_ratio"]
        self.wait_for_events = p["wait_for_events"]
        self.events_received = False
        self.end = (p["end_periods"] or math.inf, None if p["end_below_speed"] < 0 else p["end_below_speed"])
        self.ended = False
        self.startup = StartupWait(self, p["startup_timeout"])
        self.gate = LockstepGate(timeout=p["command_timeout"], first_timeout=max(p["startup_timeout"], p["command_timeout"]),
                                 release_after=math.ceil(p["failsafe_release_after"] / self.T - 1e-9),
                                 initial={"driver": {"road_wheel_angle": 0.0, "throttle": 0.0, "brake_pedal": 0.0, "clutch": 0.0},
                                          "actuators": {"brake_torque": (0.0,) * 4, "throttle": 0.0}})
        self.k = 0
        self.status = PlantStatus(mode=PlantStatus.MODE_REALTIME if self.realtime else PlantStatus.MODE_LOCKSTEP)
        self.latest = dict(self.gate.initial)  # realtime mode: the newest command of each input
        self.latest_k = {name: -1 for name in self.latest}   # ... and the sample it answers
        self.invalid_commands = 0

        self.pub_clock = self.create_publisher(Clock, "clock", CHAIN_QOS)
        self.pub_imu = self.create_publisher(Imu, "vehicle/imu", CHAIN_QOS)
        self.pub_wheels = self.create_publisher(WheelSpeeds, "vehicle/wheel_speeds", CHAIN_QOS)
        self.pub_steer = self.create_publisher(Steering, "vehicle/steering", CHAIN_QOS)
        self.pub_truth = self.create_publisher(VehicleState, "vehicle/ground_truth", CHAIN_QOS)
        self.pub_status = self.create_publisher(PlantStatus, "vehicle/status", CHAIN_QOS)
        # guarded (iesp_common.guard): only the driver's and the ABS's own commands are applied
        self.sub_driver = subscription(self, DriverCommand, "driver/command",
                                       lambda m: self._on_command("driver", driver_command, m), CHAIN_QOS)
        self.sub_act = subscription(self, ActuatorCommand, "abs/actuators",
                                    lambda m: self._on_command("actuators", actuator_command, m), CHAIN_QOS)
        for sub in (self.sub_driver, self.sub_act):   # a malformed command: refused (fail-safe applies)
            on_malformed(sub, lambda error, topic=sub.topic_name: self._on_malformed(topic, error))
        self.create_subscription(ScenarioEvents, "scenario/events", self._on_events, LATCHED_QOS)
        self.started = False
        # lockstep: poll the start conditions every 2 ms, then only the command timeout (a sample
        # advances as soon as its commands are in, not on this timer)
        self.timer = self.create_timer(self.T if self.realtime else 0.002, self._tick)
        self.timeout_poll = min(0.05, p["command_timeout"] / 10)
        self.get_logger().info(
            f"{'real-time' if self.realtime else 'lockstep'} plant: {p['vehicle'].name}, road {p['road']} mu {p['road_mu']}, "
            f"period {self.T * 1e3:g} ms, step {p['integration_step'] * 1e3:g} ms, v0 {p['initial_speed']:g} m/s, "
            f"tyre model {p['tyre_model']}")

    # -- parameters -----------------------------------------------------------------------------
    def _read_parameters(self) -> dict:
        default_car = str(config_file("iesp_vehicle_sim", "saloon.yaml"))
        p = declare_parameters(self, PlantParameters, {"vehicle_params_file": default_car}).model_dump(by_alias=True)
        p["expected_subscribers"] = parse_counts("expected_subscribers", p["expected_subscribers"], SENSOR_TOPICS)
        p["noise"] = SensorNoise(**{f: p.pop(f"noise.{f}") for f in SensorNoise.__dataclass_fields__})
        # raises ParameterError naming file and field
        p["vehicle"] = load_vehicle_params(p["vehicle_params_file"] or default_car)
        if p["max_engine_torque"] >= 0.0:
            p["vehicle"] = dataclasses.replace(p["vehicle"], max_engine_torque=p["max_engine_torque"])
        return p

    # -- inputs ---------------------------------------------------------------------------------
    def _on_command(self, name, parse, msg):
        try:
            command = parse(msg)
        except CommandError as e:
            self.invalid_commands += 1
            self.get_logger().error(f"refused: {e} (treated as missing: fail-safe applies)", throttle_duration_sec=1.0)
            return
        k = int(round(seconds_of(msg.header.stamp) / self.T))
        if self.ended:      # the answers to the last sample: nothing follows it
            return
        if self.realtime:
            if k >= self.latest_k[name]:   # the newest sample's answer (a late older one is ignored)
                self.latest[name], self.latest_k[name] = command, k
            return
        if self.gate.offer(name, k, command) and self.gate.ready():
            self._advance(self.gate.poll(time.monotonic()))

    def _on_malformed(self, topic, error):
        self.invalid_commands += 1
        self.get_logger().error(f"refused: {topic}: a malformed message ({error}; treated as missing: fail-safe "
                                f"applies)", throttle_duration_sec=1.0)

    def _on_events(self, msg: ScenarioEvents):
        """The scenario's events, all or none: a malformed or inapplicable one ends the plant with
        the error (exit code 2; a run without its scenario's burst would be a wrong run)."""
        try:
            specs = events_from(msg)
            for spec in specs:
                self.vehicle.add_event(spec)   # EventError naming the type, field and value
        except ValueError as e:   # events_from's, or an EventError
            self.get_logger().fatal(f"/scenario/events refused: {e}")
            raise SystemExit(2) from None
        self.events_received = True
        for spec, handler in zip(specs, self.vehicle.events[len(self.vehicle.events) - len(specs):]):
            late = self.vehicle.t - spec.at if spec.trigger == TIME else 0.0
            self.get_logger().info(f"event {spec.label()}: {handler.describe()}"
                                   + (f" (received {late:.3f} s late)" if late > 0 else ""))

    # -- time -----------------------------------------------------------------------------------
    def _tick(self):
        if not self.started:
            # real time starts at once, unless the run scripts ask for the whole start gate (as
            # for lockstep: every subscriber matched, the scenario's events in)
            missing = [] if self.realtime and not self.wait_for_events else self._waiting_for()
            self.startup.check(missing)
            if not missing:
                self.started = True
                drop_qos_event_handlers(self)
                if not self.realtime:
                    self.timer.timer_period_ns = round(self.timeout_poll * 1e9)
                self._publish_sample()
            return
        if self.ended:
            return
        if self.realtime:
            self._advance_with(self.latest, FAILSAFE_NONE, ())
            return
        timeouts = self.gate.timeouts
        decision = self.gate.poll(time.monotonic())
        if decision is not None:
            if self.gate.timeouts > timeouts:
                self.get_logger().warning(f"t = {self.vehicle.t:.3f} s: no {', '.join(decision.missing)} command within "
                                          f"{self.gate.timeout:g} s: fail-safe {'hold' if decision.failsafe == 1 else 'release'}",
                                          throttle_duration_sec=1.0)
            self._advance(decision)

    def _waiting_for(self) -> list:
        """What the lockstep start still waits for, one phrase each (none: start)."""
        pubs = {"/vehicle/imu": self.pub_imu, "/vehicle/wheel_speeds": self.pub_wheels,
                "/vehicle/steering": self.pub_steer, "/vehicle/ground_truth": self.pub_truth}
        missing = [] if self.events_received or not self.wait_for_events else ["/scenario/events: not received"]
        missing += [f"{sub.topic_name}: no publisher" for sub in (self.sub_driver, self.sub_act)
                    if sub.get_publisher_count() < 1]
        return missing + unmatched({t: pubs[t] for t in self.expected}, self.expected)

    def _advance(self, decision):
        self._advance_with(decision.commands, decision.failsafe, decision.missing, decision.lost)

    def _advance_with(self, commands, failsafe, missing, lost=()):
        drv, act = commands["driver"], commands["actuators"]
        if self.realtime:
            self.status.command_age = self.k - min(self.latest_k.values())
        inputs = Inputs(road_wheel_angle=drv["road_wheel_angle"], throttle=act["throttle"], clutch=drv["clutch"],
                        brake_torque=tuple(act["brake_torque"]))
        self.vehicle.step(inputs, self.T)
        self.k += 1
        self.status.failsafe = failsafe
        self.status.missing = list(missing)
        if tuple(self.status.lost) != tuple(INPUT_TOPICS[n] for n in lost):
            self.status.lost = [INPUT_TOPICS[n] for n in lost]
            self.get_logger().warning(f"t = {self.vehicle.t:.3f} s: " + (
                f"going on without {', '.join(self.status.lost)} (fail-safe) until it answers again" if lost
                else "every command is awaited again"))
        self.status.timeouts = self.gate.timeouts
        self.status.dropped = self.gate.dropped
        self.status.refused = self.invalid_commands
        self.status.flags = take_alarms(self)   # security alarms of the period's commands
        self._publish_sample()
        if self.max_sim_time and self.vehicle.t >= self.max_sim_time - 1e-12:
            self.get_logger().info(f"max_sim_time {self.max_sim_time:g} s reached after {self.k} periods; exiting")
            raise SystemExit(0)

    # -- outputs --------------------------------------------------------------------------------
    def _publish_sample(self):
        t = self.k * self.T
        stamp = stamp_of(t)
        s = self.sensor_model.measure(self.vehicle.sensors(), self.vehicle)   # noise, then the sensor faults
        gt = self.vehicle.ground_truth()
        self.pub_clock.publish(Clock(clock=stamp))
        self.pub_truth.publish(self._truth(gt, stamp))
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = stamp, "base_link"
        imu.orientation_covariance[0] = -1.0  # no orientation estimate
        imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = s.roll_rate, s.pitch_rate, s.yaw_rate
        imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = s.ax, s.ay, s.az
        self.pub_imu.publish(imu)
        ws = WheelSpeeds(omega=list(s.wheel_speeds))
        ws.header.stamp, ws.header.frame_id = stamp, "base_link"
        self.pub_wheels.publish(ws)
        st = Steering(road_wheel_angle=s.road_wheel_angle, steering_wheel_angle=s.road_wheel_angle * self.steering_ratio)
        st.header.stamp, st.header.frame_id = stamp, "base_link"
        self.pub_steer.publish(st)
        self.status.header.stamp = stamp
        self.status.step = self.k
        self.pub_status.publish(self.status)
        if run_finished(self.k, self.T, self.end[0], self.end[1], gt.speed):
            self.ended = True
            self.get_logger().info(f"t = {t:.3f} s: the scenario's end (sample {self.k}); no further samples")
        elif not self.realtime:
            self.gate.begin(self.k, time.monotonic())

    @staticmethod
    def _truth(gt, stamp) -> VehicleState:
        m = VehicleState()
        m.header.stamp, m.header.frame_id = stamp, "map"
        m.pose.position.x, m.pose.position.y, m.pose.position.z = gt.x, gt.y, gt.z
        m.pose.orientation = quaternion(gt.roll, gt.pitch, gt.yaw)
        m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = gt.vx, gt.vy, gt.vz
        m.twist.angular.x, m.twist.angular.y, m.twist.angular.z = gt.roll_rate, gt.pitch_rate, gt.yaw_rate
        m.accel.x, m.accel.y = gt.ax, gt.ay
        m.roll, m.pitch, m.yaw = gt.roll, gt.pitch, gt.yaw
        m.speed, m.beta, m.yaw_rate = gt.speed, gt.beta, gt.yaw_rate
        m.road_wheel_angle = gt.road_wheel_angle
        m.wheel_speed, m.slip_ratio, m.slip_angle = list(gt.wheel_speed), list(gt.slip_ratio), list(gt.slip_angle)
        m.normal_force, m.inflation, m.brake_torque = list(gt.normal_force), list(gt.inflation), list(gt.brake_torque)
        m.tyre_force_x, m.tyre_force_y = list(gt.long_force), list(gt.lat_force)
        m.suspension_travel = list(gt.suspension_travel)
        m.engine_torque = gt.engine_torque
        return m


def main(args=None):
    return spin_node(PlantNode, args, "plant")


if __name__ == "__main__":
    raise SystemExit(main())
