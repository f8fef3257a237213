"""The lockstep graph with its cores taken out: what its message pattern alone allows on this machine.

Every node of the real graph is here a process that does no computation: an ECU is the real
``LockstepEcu`` (stamp join, start-up gate, DirectExecutor, ``spin_node``) whose ``on_sample``
publishes default messages of its output types stamped with the sample's stamp; the plant is a
source that publishes its outputs for sample k+1 as soon as its inputs for sample k are in; the
recorder is the real recorder node writing MCAP. So the periods per second it reaches are the
bound the topics, their fan-out and the node framework set, before any vehicle dynamics or
control law costs anything: the real graph's real-time factor divided by this one says how much
of the cost is the cores.

Two message patterns (``PATTERNS``):

* ``graph``: the shipped contract (README topics table): the plant publishes /clock, IMU, wheel
  speeds, steering, ground truth and status every period; the controller a command and
  diagnostics.
* ``one_frame``: what a leaner contract would cost: the plant publishes one sensor frame (an
  ``Imu`` on /vehicle/imu stands in for IMU + wheel speeds + steering: 40 bytes fewer than that
  frame would carry) and the ground truth; the controller only its command. It is not
  implemented in the nodes: it is measured here so that the contract question can be decided on
  a figure. (The recorder takes its QoS-event handlers out of its wait set on the first
  /vehicle/status, which this pattern does not have, so here it keeps them: if anything, this
  pattern's figure is low.)
* ``ring``: the chain's 4 hops, one message each: the bare cost of a hop between processes
  through this framework.

Used by ``bench_graph.py`` (``skeleton_run``); as a script it is one node of the skeleton:
``python bench/skeleton_graph.py --pattern graph --role iesp`` (the source also takes
``--periods N --result FILE``).
"""
import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import yaml

SENSORS = ("/vehicle/imu", "/vehicle/wheel_speeds", "/vehicle/steering")
#: role -> (input topics, output topics); "plant" is the source, every topic is also recorded
PATTERNS = {
    "graph": {
        "plant": (("/driver/command", "/abs/actuators"),
                  ("/clock", *SENSORS, "/vehicle/ground_truth", "/vehicle/status")),
        "autopilot": (("/vehicle/ground_truth",), ("/driver/command",)),
        "iesp": ((*SENSORS, "/driver/command"), ("/esp/command", "/esp/diagnostics")),
        "abs": ((*SENSORS, "/driver/command", "/esp/command"), ("/abs/actuators",)),
        "scenario": (("/vehicle/ground_truth",), ()),
    },
    "one_frame": {
        "plant": (("/driver/command", "/abs/actuators"), ("/vehicle/imu", "/vehicle/ground_truth")),
        "autopilot": (("/vehicle/ground_truth",), ("/driver/command",)),
        "iesp": (("/vehicle/imu", "/driver/command"), ("/esp/command",)),
        "abs": (("/vehicle/imu", "/driver/command", "/esp/command"), ("/abs/actuators",)),
        "scenario": (("/vehicle/ground_truth",), ()),
    },
    "ring": {
        "plant": (("/abs/actuators",), ("/vehicle/imu",)),
        "autopilot": (("/vehicle/imu",), ("/driver/command",)),
        "iesp": (("/driver/command",), ("/esp/command",)),
        "abs": (("/esp/command",), ("/abs/actuators",)),
    },
}


def subscriber_counts(pattern: dict, recorder: bool = True) -> dict:
    """topic -> number of subscribing processes (the recorder included if ``recorder``)."""
    counts = {}
    for inputs, outputs in pattern.values():
        for t in (*inputs, *outputs):
            counts.setdefault(t, int(recorder))
        for t in inputs:
            counts[t] += 1
    return counts


def _stamped(cls, stamp):
    m = cls()
    if hasattr(m, "header"):
        m.header.stamp = stamp
    else:                                  # rosgraph_msgs/Clock
        m.clock = stamp
    return m


def _stamp_of(msg):
    return msg.header.stamp if hasattr(msg, "header") else msg.clock


def node_main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="one node of the skeleton graph")
    ap.add_argument("--pattern", choices=tuple(PATTERNS), required=True)
    ap.add_argument("--role", required=True)
    ap.add_argument("--periods", type=int, default=1000, help="source: samples to run")
    ap.add_argument("--period", type=float, default=0.005, help="source: T of the stamps [s]")
    ap.add_argument("--result", type=Path, help="source: JSON file for the timing")
    ap.add_argument("--no-recorder", action="store_true", help="the graph has no recorder")
    a, ros_args = ap.parse_known_args(argv)
    from rclpy.node import Node
    from iesp_common.ros import CHAIN_QOS, LockstepEcu, nanoseconds, spin_node, stamp_of
    from iesp_common.stampjoin import StampJoin
    from iesp_tools.bag import GRAPH_TOPICS
    from iesp_tools.recorder_node import message_class

    pattern = PATTERNS[a.pattern]
    inputs, outputs = pattern[a.role]
    counts = subscriber_counts(pattern, not a.no_recorder)
    classes = {t: message_class(GRAPH_TOPICS[t]) for t in (*inputs, *outputs)}

    class Ecu(LockstepEcu):
        def __init__(self):
            super().__init__(a.role, {t: (classes[t], t) for t in inputs}, {t: counts[t] for t in outputs})
            self.pubs = [(self.create_publisher(classes[t], t, CHAIN_QOS), classes[t]) for t in outputs]

        def on_sample(self, stamp, msgs):
            for pub, cls in self.pubs:
                self.publish(pub, _stamped(cls, stamp))

    class Source(Node):
        def __init__(self):
            super().__init__(a.role)
            self.pubs = [(self.create_publisher(classes[t], t, CHAIN_QOS), classes[t], counts[t]) for t in outputs]
            self.join = StampJoin(inputs)
            for t in inputs:
                self.create_subscription(classes[t], t, lambda m, t=t: self._on_input(t, m), CHAIN_QOS)
            self.k, self.t0 = 0, None
            self.gate = self.create_timer(0.002, self._start)

        def _start(self):
            if all(p.get_subscription_count() >= n for p, _, n in self.pubs):
                self.destroy_timer(self.gate)
                self.t0 = time.perf_counter()
                self._publish(0)

        def _publish(self, k):
            stamp = stamp_of(k * a.period)
            for pub, cls, _ in self.pubs:
                pub.publish(_stamped(cls, stamp))

        def _on_input(self, topic, msg):
            if self.join.offer(topic, nanoseconds(_stamp_of(msg)), msg) is None:
                return
            self.k += 1
            if self.k < a.periods:
                self._publish(self.k)
                return
            wall = time.perf_counter() - self.t0
            a.result.write_text(json.dumps({"periods": a.periods, "wall_s": wall}))
            raise SystemExit(0)

    return spin_node(Source if a.role == "plant" else Ecu, ros_args, a.role)


def skeleton_run(pattern_name: str, periods: int = 1000, period: float = 0.005, recorder: bool = True) -> float:
    """Run the skeleton graph of ``pattern_name`` (with the recorder or without) for ``periods``
    samples on a leased domain; returns its real-time factor, periods * T / the wall time from the
    first sample to the last answer (start-up not included)."""
    from iesp_common.launch import DomainLease, Graph, graph_env, parse_node

    pattern = PATTERNS[pattern_name]
    me = Path(__file__).resolve()
    with DomainLease() as lease, tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        result = tmp / "result.json"
        params = tmp / "recorder.yaml"
        params.write_text(yaml.safe_dump({"recorder": {"ros__parameters": {
            "bag_path": str(tmp / "bag"), "topics": sorted(subscriber_counts(pattern))}}}))
        specs = [parse_node(f"iesp_tools recorder --ros-args --params-file {params}")] if recorder else []
        for role in pattern:
            extra = f" --periods {periods} --period {period} --result {result}" if role == "plant" else ""
            extra += "" if recorder else " --no-recorder"
            specs.append(parse_node(f"cmd({role}): {sys.executable} {me} --pattern {pattern_name} --role {role}{extra}"))
        graph = Graph(specs, graph_env(lease.domain_id), tmp / "logs").start()
        try:
            graph.wait(timeout=120 + periods * 0.05)
        finally:
            results = graph.stop(first=("plant",))
        if not result.exists():
            logs = "\n".join(f"--- {r.name}: {r.returncode}\n{graph.output(r.name)[-2000:]}" for r in results)
            raise RuntimeError(f"skeleton graph {pattern_name!r} did not finish:\n{logs}")
        timing = json.loads(result.read_text())
    return periods * period / timing["wall_s"]


if __name__ == "__main__":
    sys.exit(node_main())
