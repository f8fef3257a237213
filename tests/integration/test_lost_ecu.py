"""A lost or frozen ECU (issue 21 item 3), over DDS with the real harness (``python -m
iesp_tools.run``): the controller SIGKILLed or SIGSTOPped, or the ABS SIGKILLed, in the middle of a
run. The run goes on and completes; the ABS brakes with the driver's pedal alone without the
controller (``node_lost:controller``), the plant goes on its fail-safe without the ABS
(``node_lost:abs``); the summary dates the loss, the harness names the node that ended, and the run
exits 5."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from iesp_common import flags
from test_recording import short_scenario

KILL_AFTER_S = 1.0      # simulated: the scenario node's progress line says the run is past it
RUN_LIMIT_S = 400.0     # wall: the harness's own limit is below it (--timeout)
#: how a node's process shows in its command line (iesp_tools.run.node_commands)
EXECUTABLE = {"controller": "/iesp_controller/controller --ros-args", "abs": "/iesp_abs/abs --ros-args"}


def children_of(pid: int) -> list[tuple[int, str]]:
    """(pid, command line) of the processes whose parent is ``pid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat[stat.rindex(")") + 2:].split()[1])
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except (OSError, ValueError):
            continue
        if ppid == pid:
            out.append((int(entry.name), cmd))
    return out


def launch_line(pid: int) -> tuple[list, dict]:
    """(argv, environment) of the running process ``pid``."""
    argv = Path(f"/proc/{pid}/cmdline").read_bytes().rstrip(b"\0").split(b"\0")
    env = dict(kv.split(b"=", 1) for kv in Path(f"/proc/{pid}/environ").read_bytes().rstrip(b"\0").split(b"\0")
               if b"=" in kv)
    return argv, env


def run_and_hit(tmp_path, node: str, sig: int, duration: float = 4.0, restart: bool = False):
    """Run the short headline scenario through the harness; once the run is past KILL_AFTER_S of
    simulated time, send ``sig`` to the ``node`` process (and with ``restart`` start it again at
    once, with its command line and environment). (exit code, printed output, summary.json)."""
    scen = short_scenario(tmp_path, duration, burst_time=2.0)
    out = tmp_path / "runs"
    proc = subprocess.Popen([sys.executable, "-m", "iesp_tools.run", str(scen), "--out", str(out),
                             "--timeout", "300"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines, victim, again = [], None, None
    try:
        deadline = time.monotonic() + RUN_LIMIT_S
        for line in proc.stdout:     # the nodes' output, echoed with their names
            lines.append(line)
            assert time.monotonic() < deadline, "the run did not end:\n" + "".join(lines[-40:])
            m = re.search(r"\[scenario\].*t = +([\d.]+) s of", line)
            if victim is None and m and float(m.group(1)) >= KILL_AFTER_S:
                found = [p for p, cmd in children_of(proc.pid) if EXECUTABLE[node] in cmd]
                assert len(found) == 1, (node, children_of(proc.pid))
                victim = found[0]
                argv, env = launch_line(victim)
                os.killpg(victim, sig)
                if restart:
                    again = subprocess.Popen(argv, env=env, stdin=subprocess.DEVNULL, start_new_session=True,
                                             stdout=(tmp_path / f"{node}-restarted.log").open("wb"),
                                             stderr=subprocess.STDOUT)
        code = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
        if victim is not None and sig == signal.SIGSTOP:
            try:
                os.killpg(victim, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if again is not None:
            os.killpg(again.pid, signal.SIGKILL)
            again.wait(timeout=30)
    text = "".join(lines)
    assert victim is not None, "the run never got past the kill time:\n" + text[-4000:]
    summary = json.loads(next(out.glob("*/summary.json")).read_text())
    return code, text, summary


def flag(summary, source, name):
    return next((r for r in summary["flags"] if (r["source"], r["name"]) == (source, name)), None)


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGSTOP], ids=["killed", "frozen"])
def test_a_lost_controller_leaves_the_abs_braking_with_the_driver_alone_and_the_run_completes(tmp_path, sig):
    code, text, summary = run_and_hit(tmp_path, "controller", sig)
    assert code == flags.EXIT_LOST_NODE, text[-4000:]
    lost = flag(summary, "abs", flags.node_lost("controller"))
    assert lost is not None, summary["flags"]
    # the loss is dated after the kill (the progress line at >= 1 s) and the ABS answered every
    # period after it without the controller: the plant never went on its fail-safe
    assert KILL_AFTER_S <= lost["first_time"] < summary["summary"]["duration"]
    assert lost["count"] >= 0.5 * (summary["summary"]["duration"] - lost["first_time"]) / 0.005
    assert not [r for r in summary["flags"] if r["kind"] == flags.FAILSAFE], summary["flags"]
    assert summary["summary"]["duration"] == pytest.approx(4.0)
    if sig == signal.SIGKILL:   # the harness saw the process end, and names it
        assert "node controller ended" in text and "node_exited:controller" in text
    assert "NODE LOST" in text


def test_a_lost_abs_leaves_the_plant_on_its_fail_safe_and_the_run_completes(tmp_path):
    code, text, summary = run_and_hit(tmp_path, "abs", signal.SIGKILL)
    assert code == flags.EXIT_LOST_NODE, text[-4000:]
    lost = flag(summary, "plant", flags.node_lost("abs"))
    assert lost is not None and KILL_AFTER_S <= lost["first_time"], summary["flags"]
    hold, release = flag(summary, "plant", "failsafe_hold"), flag(summary, "plant", "failsafe_release")
    assert hold is not None and release is not None, summary["flags"]
    assert hold["first_time"] <= release["first_time"]
    assert summary["summary"]["duration"] == pytest.approx(4.0)
    assert "node abs ended" in text and "node_exited:abs" in text


def test_a_restarted_controller_rejoins_the_running_graph(tmp_path):
    """The controller SIGKILLed at 1 s of a 20 s run and started again at once as it was: the ABS
    takes its commands again ("is back"), so the controller is missing for only part of the run."""
    code, text, summary = run_and_hit(tmp_path, "controller", signal.SIGKILL, duration=20.0, restart=True)
    assert code == flags.EXIT_LOST_NODE, text[-4000:]
    lost = flag(summary, "abs", flags.node_lost("controller"))
    assert lost is not None and KILL_AFTER_S <= lost["first_time"], summary["flags"]
    after = (summary["summary"]["duration"] - lost["first_time"]) / 0.005
    assert "/esp/command is back" in text or "esp/command is back" in text, text[-4000:]
    assert lost["count"] < after - 100, (lost, after)        # answered again for 100 periods at least
    assert not [r for r in summary["flags"] if r["kind"] == flags.SECURITY_ALARM], summary["flags"]
