"""Every iesp_msgs type crosses between two processes over DDS unchanged."""
import random

import iesp_msgs.msg
from conftest import HERE, RELIABLE, python_cmd
from iesp_common import wheels
from msgfill import fill

TYPES = sorted((getattr(iesp_msgs.msg, n) for n in dir(iesp_msgs.msg)
                if hasattr(getattr(iesp_msgs.msg, n), "SLOT_TYPES")), key=lambda t: t.__name__)
EXPECTED = {"ActuatorCommand", "DriverCommand", "EspCommand", "EspDiagnostics", "PlantStatus", "ScenarioEvent", "ScenarioEvents",
            "Steering", "Trajectory", "TrajectorySegment", "VehicleState", "WheelSpeeds"}


def test_every_type_is_covered():
    assert {t.__name__ for t in TYPES} == EXPECTED


def test_wheel_constants_match_the_core():
    m = iesp_msgs.msg.WheelSpeeds
    assert (m.FL, m.FR, m.RL, m.RR, m.N_WHEELS) == (wheels.FL, wheels.FR, wheels.RL, wheels.RR, wheels.N_WHEELS)


def test_every_type_round_trips_between_processes(graph, probe):
    graph.start(python_cmd(HERE / "echo_node.py"))
    received = {t.__name__: [] for t in TYPES}
    pubs = {}
    for t in TYPES:
        pubs[t.__name__] = probe.node.create_publisher(t, f"/rt/in/{t.__name__}", RELIABLE)
        probe.node.create_subscription(t, f"/rt/out/{t.__name__}", received[t.__name__].append, RELIABLE)
    for t in TYPES:
        probe.wait_matched(pubs[t.__name__])
        probe.wait_for_publishers(f"/rt/out/{t.__name__}")
    rng = random.Random(20261212)
    sent = {t.__name__: [fill(t(), rng) for _ in range(3)] for t in TYPES}
    for name, msgs in sent.items():
        for m in msgs:
            pubs[name].publish(m)
    probe.spin_until(lambda: all(len(received[n]) == len(sent[n]) for n in sent), "every echoed message")
    for name in sent:
        assert received[name] == sent[name], name
        # the filler really varied the content: no two messages of a type are equal
        assert sent[name][0] != sent[name][1], name


def test_nan_survives_the_wire(graph, probe):
    """NaN is carried, not dropped: the receiving ECU must see it and decide (its own tests)."""
    graph.start(python_cmd(HERE / "echo_node.py"))
    got = []
    pub = probe.node.create_publisher(iesp_msgs.msg.WheelSpeeds, "/rt/in/WheelSpeeds", RELIABLE)
    probe.node.create_subscription(iesp_msgs.msg.WheelSpeeds, "/rt/out/WheelSpeeds", got.append, RELIABLE)
    probe.wait_matched(pub)
    probe.wait_for_publishers("/rt/out/WheelSpeeds")
    m = iesp_msgs.msg.WheelSpeeds()
    m.omega = [float("nan")] * 4
    pub.publish(m)
    probe.spin_until(lambda: got, "the echoed WheelSpeeds")
    assert all(v != v for v in got[0].omega)
