"""Harness for integration tests: nodes as separate processes on an isolated DDS domain.

Fixtures
- ``ros_domain``: a ROS_DOMAIN_ID leased for the test (no other test or graph on this machine
  uses it while the test runs), discovery limited to this machine.
- ``graph``: starts nodes (``graph.start("PKG EXE --ros-args ...", "cmd: python3 x.py")``) with the
  same supervisor as ``scripts/run_graph.sh``; every process group is stopped at teardown, also
  when the test failed, and each node's output is printed (pytest shows it for failed tests).
- ``probe``: an rclpy node in the test process on the same domain, with waits on discovery
  (publishers / subscribers matched) and on messages: never a bare sleep.
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSDurabilityPolicy, QoSHistoryPolicy, QoSProfile, QoSReliabilityPolicy

from iesp_common.launch import DomainLease, Graph, graph_env, parse_node

HERE = Path(__file__).resolve().parent
#: reliable, keep-all: what the lockstep chain uses; nothing is lost in a test
RELIABLE = QoSProfile(history=QoSHistoryPolicy.KEEP_ALL, reliability=QoSReliabilityPolicy.RELIABLE,
                      durability=QoSDurabilityPolicy.VOLATILE)
DISCOVERY_TIMEOUT = float(os.environ.get("IESP_TEST_DISCOVERY_TIMEOUT", "30"))


def run_until_scenario_ends(nodes: list[str], log_dir: Path, env: dict | None = None, limit: float = 300.0,
                            what: str = "the run"):
    """Start the node specs ``nodes`` on a leased domain (``env`` added to its environment) and
    wait until a node exits (the scenario node, at the run's end), at most ``limit`` s; stop the
    graph head first (``iesp_tools.run.CHAIN_HEAD``). (results by node name, the graph)."""
    from iesp_tools.run import CHAIN_HEAD
    lease = DomainLease()
    g = Graph([parse_node(n) for n in nodes], {**graph_env(lease.domain_id), **(env or {})}, log_dir)
    try:
        g.start()
        deadline = time.monotonic() + limit
        while not g.wait(timeout=0.1):     # until a node exits: the scenario node, at the end
            assert time.monotonic() < deadline, f"{what} did not end:\n" + "\n".join(
                p.spec.name + ": " + "\n".join(p.lines[-10:]) for p in g.procs)
    finally:
        results = {r.name: r for r in g.stop(first=CHAIN_HEAD)}
        lease.release()
    return results, g


@pytest.fixture
def context():
    """An rclpy context of its own on a leased domain (a test's nodes in this process)."""
    with DomainLease() as lease:
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        yield ctx
        ctx.try_shutdown()


def python_cmd(script: Path | str, *args) -> str:
    """Node spec that runs a Python script of the tests with this interpreter."""
    return "cmd: " + " ".join([sys.executable, str(script), *map(str, args)])


class Probe:
    """The test's own rclpy node on the graph's domain."""

    def __init__(self, domain_id: int):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("test_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin_until(self, predicate, what: str, timeout: float = DISCOVERY_TIMEOUT, graph: Graph | None = None):
        """Spin the probe until predicate() holds; fail at the timeout, or at once if a process
        of ``graph`` has failed meanwhile (exited with a non-zero code; its output is shown)."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")
            if graph is not None:
                gone = [p for p in graph.procs if p.popen.poll() not in (None, 0)]
                if gone:
                    p = gone[0]
                    raise AssertionError(f"{p.spec.name} exited with code {p.popen.returncode} while waiting for {what}:\n"
                                         + "\n".join(p.lines[-40:]))
            self.executor.spin_once(timeout_sec=0.02)

    def wait_for_publishers(self, topic: str, n: int = 1, timeout: float = DISCOVERY_TIMEOUT):
        self.spin_until(lambda: self.node.count_publishers(topic) >= n, f"{n} publisher(s) on {topic}", timeout)

    def wait_for_subscribers(self, topic: str, n: int = 1, timeout: float = DISCOVERY_TIMEOUT):
        self.spin_until(lambda: self.node.count_subscribers(topic) >= n, f"{n} subscriber(s) on {topic}", timeout)

    def wait_matched(self, endpoint, n: int = 1, timeout: float = DISCOVERY_TIMEOUT):
        """Wait until a publisher (or subscription) of the probe is matched with n remote ends."""
        count = getattr(endpoint, "get_subscription_count", None) or endpoint.get_publisher_count
        self.spin_until(lambda: count() >= n, f"{endpoint.topic_name} matched with {n} remote end(s)", timeout)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


class GraphHarness:
    def __init__(self, domain_id: int, log_dir: Path):
        self.domain_id, self.log_dir = domain_id, log_dir
        self.env = graph_env(domain_id)
        self.graphs: list[Graph] = []

    def start(self, *nodes: str, grace: float = 5.0) -> Graph:
        specs = [parse_node(n, self.env) for n in nodes]
        g = Graph(specs, self.env, self.log_dir / f"graph{len(self.graphs)}", grace=grace)
        self.graphs.append(g)
        return g.start()

    def stop_all(self):
        for g in self.graphs:
            g.stop()
            for p in g.procs:
                print(f"----- {p.spec.name} (exit {p.popen.returncode}) -----\n" + "\n".join(p.lines))


@pytest.fixture
def ros_domain():
    with DomainLease() as lease:
        yield lease.domain_id


@pytest.fixture
def graph(ros_domain, tmp_path):
    h = GraphHarness(ros_domain, tmp_path / "logs")
    yield h
    h.stop_all()


@pytest.fixture
def probe(ros_domain):
    p = Probe(ros_domain)
    yield p
    p.close()
