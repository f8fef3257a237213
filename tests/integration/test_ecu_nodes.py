"""The ECU nodes over DDS give exactly what their cores give for the same inputs, once per stamp."""
import math
import re

import pytest
from sensor_msgs.msg import Imu

from conftest import RELIABLE
from iesp_abs.abs import Abs
from iesp_common.ros import driver_from, esp_from, sensors_from, stamp_of
from iesp_common.controllers import default_files, make_controller
from iesp_msgs.msg import ActuatorCommand, DriverCommand, EspCommand, EspDiagnostics, Steering, WheelSpeeds

T = 0.005
N = 120


def inputs(k):
    """A right-hand bend that tightens, then a brake application: varied values, deterministic."""
    t = k * T
    stamp = stamp_of(t)
    imu = Imu()
    imu.header.stamp = stamp
    imu.angular_velocity.z = -0.30 * min(1.0, t / 0.3) - (0.25 if k > 60 else 0.0)   # oversteer after k = 60
    imu.linear_acceleration.x = -3.0 if k > 80 else 0.0
    imu.linear_acceleration.y = -6.5 * min(1.0, t / 0.3)
    wheels = WheelSpeeds(omega=[85.0 - 0.01 * k, 84.0 - 0.01 * k, 85.2 - 0.02 * k, 84.1 - 0.5 * max(0, k - 80)])
    wheels.header.stamp = stamp
    steer = Steering(road_wheel_angle=-0.03 * min(1.0, t / 0.3), steering_wheel_angle=0.0)
    steer.header.stamp = stamp
    drv = DriverCommand(road_wheel_angle=steer.road_wheel_angle, throttle=0.2 if k < 80 else 0.0,
                        brake_pedal=0.6 if k > 80 else 0.0, clutch=0.0)
    drv.header.stamp = stamp
    if k == 100:  # a corrupted sample: the controller must send no correction, not crash
        imu.angular_velocity.z = math.nan
    return {"imu": imu, "wheels": wheels, "steering": steer, "driver": drv}


class FakePlant:
    def __init__(self, probe, topics):
        self.probe = probe
        self.pubs = {name: probe.node.create_publisher(t, topic, RELIABLE) for name, (t, topic) in topics.items()}

    def wait_matched(self):
        for p in self.pubs.values():
            self.probe.wait_matched(p)   # each with the discovery timeout

    def send(self, k, msgs, order):
        for name in order:
            self.pubs[name].publish(msgs[name])


SENSOR_TOPICS = {"imu": (Imu, "/vehicle/imu"), "wheels": (WheelSpeeds, "/vehicle/wheel_speeds"),
                 "steering": (Steering, "/vehicle/steering"), "driver": (DriverCommand, "/driver/command")}


def key(stamp):
    return stamp.sec * 10**9 + stamp.nanosec


@pytest.mark.parametrize("kind", ["iesp", "linear", "none"])
def test_controller_node_equals_its_core(graph, probe, kind):
    g = graph.start(f"iesp_controller {kind}")
    got, diags = [], []
    probe.node.create_subscription(EspCommand, "/esp/command", got.append, RELIABLE)
    probe.node.create_subscription(EspDiagnostics, "/esp/diagnostics", diags.append, RELIABLE)
    plant = FakePlant(probe, SENSOR_TOPICS)
    plant.wait_matched()
    probe.wait_for_publishers("/esp/command")
    core = make_controller(kind)
    expected = []
    for k in range(N):
        msgs = inputs(k)
        # arrival order varies: the node must join by stamp, not by order
        plant.send(k, msgs, ["driver", "imu", "wheels", "steering"] if k % 2 else ["steering", "wheels", "imu", "driver"])
        expected.append(core.step(sensors_from(msgs["imu"], msgs["wheels"], msgs["steering"]), driver_from(msgs["driver"]), T))
        # lockstep, as the plant does it: the next sample only after this one was answered
        probe.spin_until(lambda: len(got) > k and len(diags) > k, f"the answer to sample {k}", graph=g)  # noqa: B023 - called here
    assert [key(m.header.stamp) for m in got] == [key(stamp_of(k * T)) for k in range(N)]  # once each, in order
    for k, (m, d, (cmd, diag)) in enumerate(zip(got, diags, expected)):
        assert tuple(m.brake_torque_request) == cmd.brake_delta, k
        assert (m.engine_torque_cut, m.delta_m_yaw) == (cmd.engine_torque_cut, cmd.delta_m_yaw), k
        assert (d.beta_est, d.e_psi_dot, tuple(d.flags)) == (diag.beta_est, diag.e_psi_dot, diag.flags), k
    assert got[100].status == EspCommand.STATUS_INPUT_INVALID and tuple(got[100].brake_torque_request) == (0.0,) * 4
    assert got[101].status == (EspCommand.STATUS_PASSIVE if kind == "none" else EspCommand.STATUS_OK)
    if kind != "none":  # the oversteer after k = 60 is corrected by a yaw moment
        assert any(abs(m.delta_m_yaw) > 100.0 for m in got[60:100])
    else:
        assert all(m.delta_m_yaw == 0.0 and m.engine_torque_cut == 0.0 for m in got)
    # its start-up line names every calibration file it merged, in order (linear: iesp.yaml, linear_esc.yaml, ...)
    names = [f.name for f in default_files(kind)]     # the installed files: the same names
    line = rf"{kind} controller, calibration " + r" \+ ".join(r"\S+/" + re.escape(n) for n in names) + ", period"
    assert names and any(re.search(line, x) for x in g.procs[0].lines), g.procs[0].lines[:5]


def start_abs(graph, probe, spec="iesp_abs abs"):
    """The ABS node under test, a fake plant for its inputs and the list its answers land in."""
    g = graph.start(spec)
    got = []
    probe.node.create_subscription(ActuatorCommand, "/abs/actuators", got.append, RELIABLE)
    plant = FakePlant(probe, {**SENSOR_TOPICS, "esp": (EspCommand, "/esp/command")})
    plant.wait_matched()
    probe.wait_for_publishers("/abs/actuators")
    return g, got, plant


def test_abs_node_equals_its_core(graph, probe):
    g, got, plant = start_abs(graph, probe)
    core = Abs()
    expected = []
    for k in range(N):
        msgs = inputs(k)
        esp = EspCommand(brake_torque_request=[0.0, 400.0 if 60 < k < 90 else 0.0, 0.0, 0.0],
                         engine_torque_cut=30.0 if k > 60 else 0.0)
        esp.header.stamp = msgs["imu"].header.stamp
        msgs["esp"] = esp
        plant.send(k, msgs, ["esp", "driver", "imu", "wheels", "steering"])
        expected.append(core.step(sensors_from(msgs["imu"], msgs["wheels"], msgs["steering"]),
                                  driver_from(msgs["driver"]), esp_from(esp), T))
        probe.spin_until(lambda: len(got) > k, f"the answer to sample {k}", graph=g)  # noqa: B023 - called here
    assert [key(m.header.stamp) for m in got] == [key(stamp_of(k * T)) for k in range(N)]
    for k, (m, a) in enumerate(zip(got, expected)):
        assert (tuple(m.brake_torque), m.throttle) == (a.brake_torque, a.throttle), k
    assert got[70].brake_torque[1] > 0.0 and got[70].throttle == pytest.approx(0.2 * 0.7)
    assert got[100].brake_torque[0] > 0.0   # the driver's brake is applied, NaN yaw rate or not


def test_an_ecu_whose_output_lacks_a_subscriber_says_so_and_gives_up(graph, probe):
    """The ABS asked for 2 subscribers of /abs/actuators has 1 (the test's): it holds its answer,
    names the topic every STARTUP_REPORT_S and exits with code 3 after startup_timeout."""
    from iesp_common.ros import EXIT_STARTUP_TIMEOUT, STARTUP_REPORT_S
    timeout = STARTUP_REPORT_S + 10.0
    g, got, plant = start_abs(graph, probe, f"iesp_abs abs --ros-args -p expected_subscribers:=[/abs/actuators=2] "
                                            f"-p startup_timeout:={timeout}")
    msgs = inputs(0)
    msgs["esp"] = EspCommand()
    msgs["esp"].header.stamp = msgs["imu"].header.stamp
    plant.send(0, msgs, ["esp", "driver", "imu", "wheels", "steering"])
    assert g.wait(timeout=timeout + 60), "the ABS did not give up"
    results = g.stop()
    out = g.output("abs")
    assert results[0].returncode == EXIT_STARTUP_TIMEOUT and results[0].exited_by_itself, out
    assert "for /abs/actuators: 1 of 2 subscribers (giving up after" in out, out
    assert f"gave up waiting for the graph after {timeout:g} s (startup_timeout): still missing /abs/actuators: " \
           f"1 of 2 subscribers" in out, out
    assert got == []     # held, never sent


@pytest.mark.parametrize("node,param,expected", [
    ("iesp_abs abs", "control_period:=0.5", "parameter 'control_period' = 0.5: must be in [0.0001, 0.1] s"),
    ("iesp_autopilot autopilot", "pedals.schedule:=[0.0,0.5,.nan]", "parameter 'pedals.schedule[2]' = nan: must be finite"),
    ("iesp_controller controller", "controller:=nosuch", "parameter 'controller' = 'nosuch': must be a registered controller"),
    ("iesp_tools recorder", "chunk_size:=10", "parameter 'bag_path' = '': must be given (the bag directory to create)\n"
                                                "parameter 'chunk_size' = 10: must be in [1024, 67108864] bytes"),
])
def test_a_bad_parameter_refuses_to_start_naming_it(graph, node, param, expected):
    g = graph.start(f"{node} --ros-args -p {param}")
    assert g.wait(timeout=60), f"{node} did not exit"
    results = g.stop()
    name = node.split()[1]
    assert results[0].returncode == 2 and results[0].exited_by_itself, g.output(name)
    assert expected in g.output(name), g.output(name)


def test_autopilot_refuses_a_bad_speed_schedule_naming_it(graph, tmp_path):
    """A config file whose speed_schedule is bad stops the autopilot at start (not when the path comes)."""
    import yaml
    from iesp_autopilot.pilot import load_config
    cfg = load_config()
    cfg["speed_schedule"]["output_gain"] = [1.0]
    bad = tmp_path / "autopilot.yaml"
    bad.write_text(yaml.safe_dump(cfg))
    g = graph.start(f"iesp_autopilot autopilot --ros-args -p config_file:={bad}")
    assert g.wait(timeout=60), "autopilot did not exit"
    results = g.stop()
    assert results[0].returncode == 2 and results[0].exited_by_itself, g.output("autopilot")
    assert "parameter 'config_file': speed_schedule.output_gain = [1.0]" in g.output("autopilot"), g.output("autopilot")
