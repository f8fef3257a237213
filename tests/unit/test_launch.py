"""The graph supervisor's pieces that need no DDS: domain leases and node resolution."""

from pathlib import Path

import pytest

from iesp_common.launch import DomainLease, LaunchError, find_executable, graph_env, parse_node


def test_leases_on_one_machine_never_share_a_domain(tmp_path):
    leases = [DomainLease(lock_dir=tmp_path) for _ in range(10)]
    ids = [l.domain_id for l in leases]
    assert len(set(ids)) == 10 and all(1 <= d <= 101 for d in ids)
    with pytest.raises(LaunchError, match=f"ROS_DOMAIN_ID {ids[0]}: held by other graphs"):
        DomainLease(ids[0], lock_dir=tmp_path)
    leases[0].release()
    again = DomainLease(ids[0], lock_dir=tmp_path)  # free once released
    assert again.domain_id == ids[0]
    for l in leases[1:] + [again]:
        l.release()


def test_graphs_under_different_namespaces_share_a_domain_and_a_plain_graph_never_joins_them(tmp_path):
    car1 = DomainLease(7, lock_dir=tmp_path, namespace="/car1")
    car2 = DomainLease(7, lock_dir=tmp_path, namespace="/car2")
    with pytest.raises(LaunchError, match="ROS_DOMAIN_ID 7 with namespace /car1: held by other graphs"):
        DomainLease(7, lock_dir=tmp_path, namespace="/car1")
    with pytest.raises(LaunchError, match="ROS_DOMAIN_ID 7: held by other graphs"):
        DomainLease(7, lock_dir=tmp_path)
    car1.release()
    car2.release()
    DomainLease(7, lock_dir=tmp_path).release()    # free again


def test_graph_env_is_private_and_local():
    env = graph_env(42, base={"PATH": "/bin", "ROS_DOMAIN_ID": "0"})
    assert env["ROS_DOMAIN_ID"] == "42"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def _prefix(tmp_path, pkg, exe=None):
    (tmp_path / "share/ament_index/resource_index/packages").mkdir(parents=True, exist_ok=True)
    (tmp_path / "share/ament_index/resource_index/packages" / pkg).touch()
    if exe:
        path = tmp_path / "lib" / pkg / exe
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("#!/bin/sh\n")
        path.chmod(0o755)
        return path


def test_node_resolves_to_the_installed_executable_without_ros2(tmp_path):
    path = _prefix(tmp_path, "pkg_a", "node_a")
    env = {"AMENT_PREFIX_PATH": str(tmp_path), "PATH": str(tmp_path / "nothing")}
    assert find_executable("pkg_a", "node_a", env) == path
    spec = parse_node("pkg_a node_a --ros-args -p x:=1", env)
    assert spec.argv == [str(path), "--ros-args", "-p", "x:=1"] and spec.name == "node_a"


def test_node_goes_through_ros2_run_where_ros2_exists(tmp_path):
    _prefix(tmp_path, "pkg_a", "node_a")
    bindir = tmp_path / "bin"
    bindir.mkdir()
    (bindir / "ros2").write_text("#!/bin/sh\n")
    (bindir / "ros2").chmod(0o755)
    spec = parse_node("pkg_a node_a", {"AMENT_PREFIX_PATH": str(tmp_path), "PATH": str(bindir)})
    assert spec.argv == [str(bindir / "ros2"), "run", "pkg_a", "node_a"]


def test_unknown_package_and_executable_are_named(tmp_path):
    _prefix(tmp_path, "pkg_a", "node_a")
    env = {"AMENT_PREFIX_PATH": str(tmp_path), "PATH": ""}
    with pytest.raises(LaunchError, match="package 'pkg_b' not found"):
        parse_node("pkg_b node_a", env)
    with pytest.raises(LaunchError, match="package 'pkg_a' has no executable 'node_x'"):
        parse_node("pkg_a node_x", env)
    with pytest.raises(LaunchError, match="expected 'PKG EXE"):
        parse_node("pkg_a", env)


def test_cmd_specs_take_a_label():
    assert parse_node("cmd(ctl): ./my_ctl --fast").name == "ctl"
    assert parse_node("cmd: /usr/bin/env true").argv == ["/usr/bin/env", "true"]
    with pytest.raises(LaunchError, match="empty command"):
        parse_node("cmd:   ")


def test_stop_goes_one_node_at_a_time_named_first_then_in_reverse_start_order(tmp_path):
    """Each process, on SIGINT, logs 'NAME+', takes 0.3 s to stop, logs 'NAME-' and exits: with
    ``first=("b",)`` of a, b, c, d the log must be b+ b- d+ d- c+ c- a+ a- (nobody is told to
    stop while another is still stopping: what keeps Fast DDS's teardown deadlock away)."""
    import sys
    import time

    from iesp_common.launch import Graph, NodeSpec
    out = tmp_path / "order"
    code = ("import signal, sys, time\n"
            "def h(*_):\n    open(sys.argv[2], 'a').write(sys.argv[1] + '+\\n'); time.sleep(0.3)\n"
            "    open(sys.argv[2], 'a').write(sys.argv[1] + '-\\n'); sys.exit(0)\n"
            "signal.signal(signal.SIGINT, h)\nopen(sys.argv[2] + '.' + sys.argv[1], 'w').close()\n"
            "while True: time.sleep(0.01)\n")
    specs = [NodeSpec(n, [sys.executable, "-c", code, n, str(out)]) for n in "abcd"]
    g = Graph(specs, env={"PATH": "/usr/bin:/bin"}, log_dir=tmp_path / "logs", grace=5.0).start()
    deadline = time.monotonic() + 30
    while not all((tmp_path / f"order.{n}").exists() for n in "abcd") and time.monotonic() < deadline:
        time.sleep(0.01)
    results = g.stop(first=("b",))
    assert out.read_text().split() == ["b+", "b-", "d+", "d-", "c+", "c-", "a+", "a-"]
    assert all(not r.exited_by_itself and not r.failed for r in results), results


def test_a_node_that_ignores_sigint_is_forced_after_the_others_stopped(tmp_path):
    """'b' ignores SIGINT: 'c' and 'a' still stop on SIGINT (one grace period later for 'a'), 'b'
    is forced with SIGTERM and marked failed. Each process says it is ready (its handler set)
    with a file, so a slow start on a loaded machine does not matter."""
    import sys
    import time

    from iesp_common.launch import Graph, NodeSpec
    code = ("import signal, sys, time\n"
            "signal.signal(signal.SIGINT, signal.SIG_IGN if sys.argv[1] == 'b' else lambda *_: sys.exit(0))\n"
            "open(sys.argv[2], 'w').close()\n"
            "while True: time.sleep(0.01)\n")
    specs = [NodeSpec(n, [sys.executable, "-c", code, n, str(tmp_path / f"ready.{n}")]) for n in "abc"]
    g = Graph(specs, env={"PATH": "/usr/bin:/bin"}, log_dir=tmp_path / "logs", grace=3.0).start()
    deadline = time.monotonic() + 30
    while not all((tmp_path / f"ready.{n}").exists() for n in "abc") and time.monotonic() < deadline:
        time.sleep(0.01)
    by_name = {r.name: r for r in g.stop()}
    assert by_name["b"].forced == "SIGTERM" and by_name["b"].failed
    assert all(not by_name[n].forced and not by_name[n].failed and by_name[n].returncode == 0 for n in "ac"), by_name


def test_a_node_stops_when_its_launcher_dies_without_stopping_it(tmp_path):
    """A Graph's process SIGKILLed (a campaign worker killed, the OOM killer): its node, started
    with IESP_LAUNCHER_PID, gets its normal stop (SIGTERM) from ``watch_launcher`` within about
    LAUNCHER_POLL_S; the same program started without it has no watch."""
    import os
    import subprocess
    import sys
    import time
    from pathlib import Path

    from iesp_common import launch
    assert launch.watch_launcher({}) is None and launch.watch_launcher({launch.LAUNCHER_PID_ENV: "x"}) is None
    node = ("import signal, sys, time\n"
            "from iesp_common.launch import watch_launcher\n"
            "signal.signal(signal.SIGTERM, lambda *_: (open(sys.argv[1], 'w').close(), sys.exit(0)))\n"
            "watch_launcher()\n"
            "open(sys.argv[2], 'w').close()\n"
            "while True: time.sleep(0.01)\n")
    launcher = ("import os, sys, time\n"
                "from iesp_common.launch import Graph, NodeSpec\n"
                "g = Graph([NodeSpec('n', [sys.executable, '-c', sys.argv[1], sys.argv[2], sys.argv[3]])],\n"
                "          env=dict(os.environ), log_dir=sys.argv[4]).start()\n"
                "print(g.procs[0].popen.pid, flush=True)\n"
                "time.sleep(600)\n")
    stopped, ready = tmp_path / "stopped", tmp_path / "ready"
    src = str(Path(launch.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.Popen([sys.executable, "-c", launcher, node, str(stopped), str(ready), str(tmp_path / "logs")],
                         env=env, stdout=subprocess.PIPE, text=True)
    try:
        pid = int(p.stdout.readline())
        deadline = time.monotonic() + 60
        while not ready.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert ready.exists() and not stopped.exists()
        p.kill()
        p.wait(timeout=30)
        deadline = time.monotonic() + 30
        while launch.process_start_time(pid) is not None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert stopped.exists() and launch.process_start_time(pid) is None, "the orphaned node did not stop"
    finally:
        if p.poll() is None:
            p.kill()


def test_startup_gate_phrases_name_each_unmatched_topic():
    """The start-up wait's phrases (one helper for the ECUs, the plant, the replay and the scenario
    node): a topic below its expected count is named with both counts, one at or above it is not,
    and a topic with no expected count needs one subscriber; the expected_subscribers parser
    refuses a topic that is not an output or a count that is not a whole number."""
    from iesp_common.ros import parse_counts, unmatched

    class Pub:
        def __init__(self, n):
            self.n = n

        def get_subscription_count(self):
            return self.n

    pubs = {"/vehicle/imu": Pub(1), "/vehicle/steering": Pub(3), "/scenario/events": Pub(0)}
    expected = {"/vehicle/imu": 3, "/vehicle/steering": 3}
    assert unmatched(pubs, expected) == ["/vehicle/imu: 1 of 3 subscribers", "/scenario/events: 0 of 1 subscribers"]
    assert unmatched({"/vehicle/imu": Pub(4)}, expected) == []
    assert parse_counts("expected_subscribers", ["/vehicle/imu=2"], ("/vehicle/imu",)) == {"/vehicle/imu": 2}
    for bad in (["/other=2"], ["/vehicle/imu=two"], ["/vehicle/imu"]):
        with pytest.raises(ValueError, match="expected_subscribers"):
            parse_counts("expected_subscribers", bad, ("/vehicle/imu",))


def test_a_run_whose_graph_never_ends_stops_at_its_default_wall_clock_limit(tmp_path, monkeypatch, capsys):
    """Issue 21 item 3: a run has a wall-clock limit derived from its duration (a frozen node must
    not hang it for ever). A graph that never ends (a fake: no process) is stopped once the default
    limit of the scenario's duration has passed: exit 1, the time-out and the default named, the
    graph stopped once; with --timeout the given limit is used instead."""
    import time as time_mod
    from iesp_common.launch import NodeResult
    from iesp_tools import run as run_mod
    scen = Path(__file__).resolve().parents[2] / "scenarios" / "bend100_no_burst.yaml"
    durations, stopped = [], []

    class NeverEnds:
        def __init__(self, specs, env, log_dir, echo=None):
            self.names = [s.name for s in specs]
            Path(log_dir).mkdir(parents=True, exist_ok=True)   # as the real one makes it

        def start(self):
            pass

        def wait(self, timeout=None, ignore=()):
            time_mod.sleep(0.01)
            return False

        def stop(self, first=()):
            stopped.append(True)
            return [NodeResult(n, 0, None, False) for n in self.names]

    def tiny_default(duration):
        durations.append(duration)
        return 0.2
    real_default = run_mod.default_timeout
    monkeypatch.setattr(run_mod, "Graph", NeverEnds)
    monkeypatch.setattr(run_mod, "default_timeout", tiny_default)
    t0 = time_mod.monotonic()
    code, _, summary = run_mod.run(str(scen), tmp_path / "default", quiet=True)
    assert code == 1 and summary is None and stopped == [True] and durations == [20.0]
    assert 0.2 <= time_mod.monotonic() - t0
    err = capsys.readouterr().err
    assert "timed out after 0.2 s (the default: 20 s per simulated second + 120 s)" in err
    code, _, _ = run_mod.run(str(scen), tmp_path / "given", quiet=True, timeout=0.1)
    assert code == 1 and durations == [20.0] and "timed out after 0.1 s (--timeout)" in capsys.readouterr().err
    assert real_default(20.0) == 520.0   # the README's figure for a 20 s scenario
