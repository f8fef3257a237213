"""scripts/run_graph.sh: nodes in separate processes; Ctrl-C, a crash, or a clean end stops them all."""
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from conftest import HERE, Probe

ROOT = HERE.parents[1]
RUN_GRAPH = ROOT / "scripts" / "run_graph.sh"
DUMMY = HERE / "dummy_node.py"


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ", 1)[1][0] != "Z"  # a zombie is dead, only not yet reaped
    except FileNotFoundError:
        return False


class RunGraph:
    """scripts/run_graph.sh started the way a user starts it, its output collected as it comes."""

    def __init__(self, tmp_path: Path, *nodes: str, extra=(), env=None):
        self.pid_dir = pid_dir(tmp_path)
        self.lines = []
        self.proc = subprocess.Popen([str(RUN_GRAPH), "--log-dir", str(tmp_path / "logs"), *extra, *nodes],
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                     env=env or os.environ.copy())
        self._reader = threading.Thread(target=lambda: [self.lines.append(l.rstrip("\n")) for l in self.proc.stdout],
                                        daemon=True)
        self._reader.start()

    def wait_line(self, pattern, timeout=30):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(self.lines):
                m = re.search(pattern, line)
                if m:
                    return m
            if self.proc.poll() is not None and not self._reader.is_alive():
                break
            time.sleep(0.02)
        raise AssertionError(f"no line matching {pattern!r} in run_graph output:\n" + "\n".join(self.lines))

    def domain(self) -> int:
        return int(self.wait_line(r"ROS_DOMAIN_ID=(\d+)").group(1))

    def pids(self, names):
        out = []
        for n in names:
            out += [int(x) for x in (self.pid_dir / f"{n}.pids").read_text().split()]
        return out

    def wait(self, timeout=60):
        rc = self.proc.wait(timeout=timeout)
        self._reader.join(timeout=5)
        return rc

    def output(self):
        return "\n".join(self.lines)

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()


def pid_dir(tmp_path: Path) -> Path:
    d = tmp_path / "pids"
    d.mkdir(exist_ok=True)
    return d


def dummy(tmp_path, name, *flags):
    """Node spec of a dummy node started directly (not through ros2 run)."""
    return f"cmd({name}): {sys.executable} {DUMMY} --name {name} --pid-dir {pid_dir(tmp_path)} " + " ".join(flags)


def wait_nodes_up(domain, names):
    """Until every named dummy node's topic is seen on the graph's domain (discovery, not a sleep)."""
    probe = Probe(domain)
    try:
        for n in names:
            probe.wait_for_publishers(f"/dummy/{n}")
    finally:
        probe.close()


@pytest.fixture
def fake_ros2_prefix(tmp_path):
    """An ament prefix with package 'fakepkg' whose executable 'dummy' is the dummy node, and a
    `ros2` on PATH that, like the real one, does not forward SIGINT to the node it runs."""
    prefix = tmp_path / "prefix"
    (prefix / "share/ament_index/resource_index/packages").mkdir(parents=True)
    (prefix / "share/ament_index/resource_index/packages/fakepkg").touch()
    exe = prefix / "lib/fakepkg/dummy"
    exe.parent.mkdir(parents=True)
    exe.write_text(f"#!/bin/sh\nexec {sys.executable} {DUMMY} \"$@\"\n")
    exe.chmod(0o755)
    env = os.environ.copy()
    env["AMENT_PREFIX_PATH"] = f"{prefix}{os.pathsep}{env.get('AMENT_PREFIX_PATH', '')}"
    env["PATH"] = f"{HERE / 'fake_ros2'}{os.pathsep}{env['PATH']}"
    env["FAKE_ROS2_LOG"] = str(tmp_path / "fake_ros2.log")
    return env


def test_ctrl_c_stops_every_node_and_child(tmp_path, fake_ros2_prefix):
    nodes = [f"fakepkg dummy --name a --child --pid-dir {pid_dir(tmp_path)}",
             dummy(tmp_path, "b", "--child"), dummy(tmp_path, "c")]
    rg = RunGraph(tmp_path, *nodes, env=fake_ros2_prefix)
    try:
        wait_nodes_up(rg.domain(), "abc")
        pids = rg.pids("abc")
        assert len(pids) == 5 and all(alive(p) for p in pids)
        # 'a' went through `ros2 run`, which swallows SIGINT: only signalling its group stops the node
        runs = (tmp_path / "fake_ros2.log").read_text().split("\n")
        assert any(r.endswith("run fakepkg dummy") for r in runs), runs
        rg.proc.send_signal(signal.SIGINT)
        rc = rg.wait(timeout=60)
    finally:
        rg.kill()
    assert rc == 130, rg.output()
    assert [p for p in pids if alive(p)] == [], rg.output()
    assert "FAILED" not in rg.output()
    assert (tmp_path / "logs" / "dummy.log").read_text().strip().endswith("a: stopped")


def end_when_up(rg, tmp_path, names):
    """Once every named node is up (its pid file written, its topic seen), let the one started with
    ``--exit-when`` end: an event, not a delay that a slow start could outlast."""
    wait_nodes_up(rg.domain(), names)
    (tmp_path / "end").touch()


def test_a_crashing_node_stops_the_others_and_fails_the_run(tmp_path):
    rg = RunGraph(tmp_path, dummy(tmp_path, "crash", f"--exit-when {tmp_path / 'end'} --exit-code 3"),
                  dummy(tmp_path, "ok", "--child"))
    try:
        end_when_up(rg, tmp_path, ["crash", "ok"])
        rc = rg.wait(timeout=90)
    finally:
        rg.kill()
    assert rc == 1, rg.output()
    out = rg.output()
    assert re.search(r"crash\s+exited with code 3\s+FAILED", out), out
    assert re.search(r"ok\s+stopped with code 0", out), out
    assert [p for p in rg.pids(["crash", "ok"]) if alive(p)] == []


def test_a_clean_end_stops_the_others_and_succeeds(tmp_path):
    rg = RunGraph(tmp_path, dummy(tmp_path, "done", f"--exit-when {tmp_path / 'end'}"), dummy(tmp_path, "other"))
    try:
        end_when_up(rg, tmp_path, ["done", "other"])
        rc = rg.wait(timeout=90)
    finally:
        rg.kill()
    assert rc == 0, rg.output()
    assert [p for p in rg.pids(["done", "other"]) if alive(p)] == []


def test_a_node_that_ignores_sigint_is_killed_and_reported(tmp_path):
    rg = RunGraph(tmp_path, dummy(tmp_path, "stubborn", "--ignore-sigint"), dummy(tmp_path, "fine"),
                  extra=["--grace", "1"])
    try:
        wait_nodes_up(rg.domain(), ["stubborn", "fine"])
        rg.proc.send_signal(signal.SIGINT)
        rc = rg.wait(timeout=60)
    finally:
        rg.kill()
    out = rg.output()
    assert rc == 1, out
    assert re.search(r"stubborn\s+stopped with code -15 after SIGTERM\s+FAILED", out), out
    assert [p for p in rg.pids(["stubborn", "fine"]) if alive(p)] == []


def test_an_unknown_package_is_refused_before_anything_starts(tmp_path):
    rg = RunGraph(tmp_path, "no_such_pkg some_exe")
    assert rg.wait(timeout=60) == 2
    assert "package 'no_such_pkg' not found" in rg.output()
    assert not (tmp_path / "logs").exists()
