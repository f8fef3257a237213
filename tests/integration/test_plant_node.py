"""The plant node over DDS: lockstep determinism, fail-safe on missing / invalid commands, bad parameters."""
import math

import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu

from conftest import RELIABLE
from iesp_common.ros import LATCHED_QOS
from iesp_msgs.msg import (ActuatorCommand, DriverCommand, PlantStatus, ScenarioEvent, ScenarioEvents, Steering,
                           VehicleState, WheelSpeeds)

T = 0.005


#: the fake ECUs answer on ground truth: the plant must not start before that subscription matched
EXPECTED = "expected_subscribers:=[/vehicle/imu=1,/vehicle/wheel_speeds=1,/vehicle/steering=1,/vehicle/ground_truth=1]"


def plant(*params):
    return "iesp_vehicle_sim plant --ros-args " + " ".join(f"-p {p}" for p in (EXPECTED, *params))


class FakeEcus:
    """The test process as driver and ABS: answers each sample k with commands stamped t_k."""

    def __init__(self, probe, steer, brake, actuators_ok=lambda k: True):
        self.probe, self.steer, self.brake, self.actuators_ok = probe, steer, brake, actuators_ok
        n = probe.node
        self.truth_bytes, self.truths, self.status = [], [], []
        self.pub_d = n.create_publisher(DriverCommand, "/driver/command", RELIABLE)
        self.pub_a = n.create_publisher(ActuatorCommand, "/abs/actuators", RELIABLE)
        n.create_subscription(VehicleState, "/vehicle/ground_truth", self.on_truth, RELIABLE)
        n.create_subscription(PlantStatus, "/vehicle/status", self.status.append, RELIABLE)
        for t, topic in ((Imu, "/vehicle/imu"), (WheelSpeeds, "/vehicle/wheel_speeds"), (Steering, "/vehicle/steering")):
            n.create_subscription(t, topic, lambda m: None, RELIABLE)

    def on_truth(self, msg):
        self.truth_bytes.append(serialize_message(msg))
        self.truths.append(msg)
        k = round((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9) / T)
        d = DriverCommand(road_wheel_angle=self.steer(k), throttle=0.0, brake_pedal=0.0, clutch=1.0)
        d.header.stamp = msg.header.stamp
        self.pub_d.publish(d)
        a = ActuatorCommand(brake_torque=[self.brake(k)] * 4, throttle=0.0)
        if not self.actuators_ok(k):
            a.brake_torque = [math.nan] * 4
        a.header.stamp = msg.header.stamp
        self.pub_a.publish(a)

    def run(self, n, graph=None, timeout=600):
        self.probe.spin_until(lambda: len(self.truths) >= n + 1 and len(self.status) >= n + 1,
                              f"{n + 1} ground-truth and status samples", timeout, graph)


def steer_ramp(k):
    return -0.04 * min(1.0, k * T / 0.5)  # to the right, like the paper's bend


def test_lockstep_run_is_byte_for_byte_repeatable(graph, probe):
    n = 400  # 2 s at 5 ms
    runs = []
    for _ in range(2):
        g = graph.start(plant("initial_speed:=26.39", f"max_sim_time:={n * T}", "command_timeout:=30.0"))
        drv = FakeEcus(probe, steer_ramp, lambda k: 300.0 if k > 200 else 0.0)
        drv.run(n, g)
        assert g.wait(timeout=120), "plant did not exit at max_sim_time"
        assert g.stop()[0].returncode == 0
        runs.append(drv.truth_bytes[: n + 1])
        probe.node.destroy_publisher(drv.pub_d), probe.node.destroy_publisher(drv.pub_a)
        for s in list(probe.node.subscriptions):
            probe.node.destroy_subscription(s)
        assert all(st.failsafe == PlantStatus.FAILSAFE_NONE for st in drv.status)
    assert runs[0] == runs[1]
    last = drv.truths[n]
    assert last.header.stamp.sec == 2 and last.header.stamp.nanosec == 0
    assert last.yaw_rate < -0.05 and last.speed < 26.39  # it turned right and the brakes slowed it
    assert len(set(runs[0])) == n + 1                   # the state really changed every period


def test_missing_or_invalid_commands_trigger_hold_then_release(graph, probe):
    g = graph.start(plant("initial_speed:=20.0", "command_timeout:=0.25", "failsafe_release_after:=0.05"))
    # from sample 20 on, the "ABS" sends NaN brake torques: refused, so treated as missing
    drv = FakeEcus(probe, lambda k: 0.0, lambda k: 800.0, actuators_ok=lambda k: k < 20)
    drv.run(70, g, timeout=300)
    by_step = {st.step: st for st in drv.status}
    # Before sample 20 every command is valid, but this test process answers them: a stall of it
    # longer than the 0.25 s timeout makes that period a (correct) HOLD. Such periods are counted,
    # not expected absent; everything from sample 20 on is decided by the NaN, not by timing.
    stalled = [k for k in range(1, 21) if by_step[k].failsafe != PlantStatus.FAILSAFE_NONE]
    assert all(by_step[k].failsafe == PlantStatus.FAILSAFE_HOLD and by_step[k].missing for k in stalled), stalled
    held = [k for k in range(21, 71) if by_step[k].failsafe == PlantStatus.FAILSAFE_HOLD]
    released = [k for k in range(21, 71) if by_step[k].failsafe == PlantStatus.FAILSAFE_RELEASE]
    assert held == list(range(21, 31)) and released == list(range(31, 71)), (held, released)
    # sample 20's refused command cost one timeout; the ABS is lost from then on (a refused command
    # is no answer): the next periods go on the fail-safe at once, without waiting
    assert by_step[40].missing == ["actuators"] and by_step[40].lost == ["/abs/actuators"], by_step[40]
    assert 1 <= by_step[40].timeouts - by_step[20].timeouts <= 1 + len([k for k in stalled if k >= 20]), \
        (by_step[20], by_step[40], stalled)
    # brakes hold their demand during HOLD, then the hydraulics release them
    assert min(drv.truths[30].brake_torque) > 100.0
    assert max(drv.truths[70].brake_torque) < 0.05 * max(drv.truths[30].brake_torque)
    assert "refused: /abs/actuators: field 'brake_torque[0]' = nan" in "\n".join(g.procs[0].lines)


@pytest.mark.parametrize("param,expected", [
    ("road_mu:=-1.0", "parameter 'road_mu' = -1.0: must be in [0.05, 1.5]"),
    ("road_mu:=.nan", "parameter 'road_mu' = nan: must be finite"),
    ("road_mu:=1", "parameter 'road_mu' = 1: must be a double (write 1.0)"),
    ("noise_seed:=0.5", "parameter 'noise_seed' = 0.5: must be an integer"),
    ("noise.accel_std:=-0.1", "parameter 'noise.accel_std' = -0.1: must be >= 0"),
    ("integration_step:=0.000000001", "parameter 'integration_step' = 1e-09: must be in [1e-05, 0.01] s"),
    ("control_period:=0.0045", "parameter 'control_period' = 0.0045: must be a whole multiple of integration_step"),
    ("mode:=fast", "parameter 'mode' = 'fast': must be one of lockstep, realtime"),
    ("vehicle_params_file:=/nonexistent/car.yaml", "/nonexistent/car.yaml"),
    ("tyre_model:=magic", "parameter 'tyre_model' = 'magic': must be a registered tyre model: one of paper, pacejka"),
])
def test_bad_parameters_refuse_to_start(graph, param, expected):
    g = graph.start(plant(param))
    assert g.wait(timeout=30), "plant did not exit"
    results = g.stop()
    assert results[0].returncode == 2 and results[0].exited_by_itself
    assert expected in g.output("plant"), g.output("plant")


def test_a_bad_scenario_event_ends_the_plant_with_the_reason(graph, probe):
    """The plant waits for /scenario/events (wait_for_events) and refuses an event its handler
    cannot apply: exit 2, the message names the event, field and value, no traceback."""
    g = graph.start(plant("wait_for_events:=true"))
    pub = probe.node.create_publisher(ScenarioEvents, "/scenario/events", LATCHED_QOS)
    pub.publish(ScenarioEvents(events=[ScenarioEvent(type="friction_patch", trigger=ScenarioEvent.TRIGGER_TIME, at=1.0,
                                                     wheels=[True, False, False, False], names=["mu", "length"],
                                                     values=[7.0, 10.0])]))
    assert g.wait(timeout=120), "plant did not exit"
    results = g.stop()
    out = g.output("plant")
    assert results[0].returncode == 2 and results[0].exited_by_itself, out
    assert "/scenario/events refused: event friction_patch: field 'mu' = 7.0: must be in [0.05, 1.5]" in out, out
    assert "Traceback" not in out


def test_a_plant_whose_graph_never_comes_says_what_it_waits_for_and_gives_up(graph, probe):
    """Alone but for one subscriber of /vehicle/imu (of the 2 asked) and one driver: every
    STARTUP_REPORT_S a line naming what is missing; after startup_timeout exit code 3 naming it."""
    from iesp_common.ros import EXIT_STARTUP_TIMEOUT, STARTUP_REPORT_S
    probe.node.create_subscription(Imu, "/vehicle/imu", lambda m: None, RELIABLE)
    probe.node.create_publisher(DriverCommand, "/driver/command", RELIABLE)
    timeout = STARTUP_REPORT_S + 10.0      # the test's endpoints are matched long before it
    g = graph.start("iesp_vehicle_sim plant --ros-args -p expected_subscribers:=[/vehicle/imu=2] "
                    f"-p startup_timeout:={timeout}")
    assert g.wait(timeout=timeout + 60), "plant did not give up"
    results = g.stop()
    out = g.output("plant")
    assert results[0].returncode == EXIT_STARTUP_TIMEOUT and results[0].exited_by_itself, out
    missing = "/abs/actuators: no publisher; /vehicle/imu: 1 of 2 subscribers"
    assert f"s for {missing} (giving up after {timeout:g} s, startup_timeout)" in out, out
    assert f"gave up waiting for the graph after {timeout:g} s (startup_timeout): still missing {missing}" in out, out
    assert "Traceback" not in out


def test_a_bad_iesp_executor_refuses_to_start(graph):
    graph.env["IESP_EXECUTOR"] = "fast"
    g = graph.start(plant())
    assert g.wait(timeout=30), "plant did not exit"
    results = g.stop()
    assert results[0].returncode == 2 and results[0].exited_by_itself
    assert "environment variable IESP_EXECUTOR='fast': expected one of direct, rclpy" in g.output("plant")


def test_realtime_mode_runs_without_waiting_and_applies_the_latest_command(graph, probe):
    """Real-time mode is for humans or hardware in the loop: the plant never waits for a command.
    The run is long (60 s of sim time) so that no wall-clock window decides the test; it is stopped
    once the command has acted."""
    g = graph.start(plant("mode:=realtime", "initial_speed:=20.0", "max_sim_time:=60.0"))
    truths, statuses = [], []
    probe.node.create_subscription(VehicleState, "/vehicle/ground_truth", truths.append, RELIABLE)
    probe.node.create_subscription(PlantStatus, "/vehicle/status", statuses.append, RELIABLE)
    pub = probe.node.create_publisher(DriverCommand, "/driver/command", RELIABLE)
    probe.wait_matched(pub)
    probe.spin_until(lambda: len(truths) >= 40, "40 samples with no command at all", graph=g)
    straight = truths[-1]
    # an unstamped command (stamp 0): real-time mode takes whatever is newest
    pub.publish(DriverCommand(road_wheel_angle=0.05, throttle=0.0, brake_pedal=0.0, clutch=1.0))
    probe.spin_until(lambda: truths[-1].yaw_rate > 0.1, "the car turning left on the latest command", graph=g)
    [result] = g.stop()
    assert result.returncode == 0 and not result.exited_by_itself, result
    assert abs(straight.yaw_rate) < 1e-6
    assert statuses and all(s.mode == PlantStatus.MODE_REALTIME for s in statuses)
    # no ABS command ever came: the applied commands are as old as the run (counted from sample -1)
    assert all(s.command_age == s.step for s in statuses[1:]), [(s.step, s.command_age) for s in statuses[:5]]
    # samples come every period of sim time, whatever the test process missed of them
    stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in truths]
    assert all(b - a == round(T * 1e9) for a, b in zip(stamps, stamps[1:])), "a sample was skipped or repeated"


def test_realtime_mode_ends_at_max_sim_time(graph):
    g = graph.start(plant("mode:=realtime", "initial_speed:=20.0", "max_sim_time:=0.5"))
    assert g.wait(timeout=120), "the real-time plant did not end at max_sim_time"
    [result] = g.stop()
    assert result.exited_by_itself and result.returncode == 0, result


def test_the_shipped_parameter_file_starts_the_plant_with_its_values(graph, probe):
    from iesp_common.config import config_file
    g = graph.start(f"iesp_vehicle_sim plant --ros-args --params-file {config_file('iesp_vehicle_sim', 'plant.yaml')} "
                    "-p max_sim_time:=0.01")
    probe.spin_until(lambda: "lockstep plant: saloon, road dry mu 0.9, period 5 ms, step 1 ms" in g.output("plant"),
                     "the plant's start-up line", graph=g)
    # it waits for its ECUs; SIGINT (Ctrl-C) ends it cleanly, without escalation
    [result] = g.stop()
    assert not result.exited_by_itself and result.forced is None and result.returncode == 0, result
