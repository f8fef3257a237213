"""Campaigns on a real Dask cluster on this machine (issue 19): a ``dask scheduler`` and two
``dask worker`` processes started here on 127.0.0.1 (``dask`` is the command users type; these
tests start the same modules with this interpreter), the campaign sent to it with
``--scheduler``; results equal to the embedded default's to the last bit, in-process and through
the node graph; a worker SIGKILLed in the middle of a graph run loses nothing and leaves no node
behind; a worker with other code refuses; an unreachable scheduler is a clear error."""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from iesp_common.launch import process_start_time
from test_campaign_graph import cli, results as rows, tiny as campaign

START_TIMEOUT_S = 60.0


@contextmanager
def dask_cluster(tmp_path, n_workers=2, env=None, name="c"):
    """A scheduler and ``n_workers`` one-thread workers on 127.0.0.1; yields (address, client)."""
    from distributed import Client
    env = {**os.environ, **(env or {})}
    sfile = tmp_path / f"{name}-scheduler.json"
    logs = tmp_path / f"{name}-logs"
    logs.mkdir()
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--dashboard-address", ":0", "--scheduler-file", str(sfile)],
                              env=env, stdout=(logs / "scheduler.log").open("w"), stderr=subprocess.STDOUT,
                              start_new_session=True)]
    client = None
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while not sfile.exists():
            assert time.monotonic() < deadline and procs[0].poll() is None, (logs / "scheduler.log").read_text()
            time.sleep(0.1)
        for i in range(n_workers):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(sfile), "--nthreads",
                 "1", "--host", "127.0.0.1", "--name", f"w{i}"], env=env,
                stdout=(logs / f"worker{i}.log").open("w"), stderr=subprocess.STDOUT, start_new_session=True))
        client = Client(scheduler_file=str(sfile), timeout=START_TIMEOUT_S)
        client.wait_for_workers(n_workers, timeout=START_TIMEOUT_S)
        yield client.scheduler.address, client
    finally:
        if client is not None:
            client.close()
        for p in procs:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=30)


def test_an_external_cluster_gives_the_embedded_results_to_the_last_bit(tmp_path):
    camp = campaign(tmp_path, {"controller": ["iesp", "none"], "mu_burst": [0.05, 0.4]})
    small = campaign(tmp_path / "small", {"controller": ["iesp", "none"], "mu_burst": [0.05]})   # 2 of the 4
    r = subprocess.run(cli("run", camp, "--mode", "inprocess", "--workers", 2, "--out", tmp_path / "embedded"),
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "dask: 2 worker(s) on an embedded LocalCluster" in r.stdout
    with dask_cluster(tmp_path) as (address, client):
        workers = set(client.scheduler_info()["workers"])
        for mode, c, out in (("inprocess", camp, "ext-inprocess"), ("graph", small, "ext-graph")):
            r = subprocess.run(cli("run", c, "--mode", mode, "--scheduler", address, "--out", tmp_path / out),
                               capture_output=True, text=True, timeout=900)
            assert r.returncode == 0, r.stdout + r.stderr
            assert f"dask: 2 worker(s) on scheduler {address}; dashboard http" in r.stdout, r.stdout
            got, _ = rows(tmp_path / out)
            assert len(got) == (4 if mode == "inprocess" else 2) and all(x["status"] == "ok" for x in got)
            assert {x["worker"] for x in got} <= workers, "a result from a worker not in the cluster"
            r = subprocess.run(cli("compare", tmp_path / "embedded", tmp_path / out), capture_output=True, text=True,
                               timeout=60)
            n = len(got)
            assert r.returncode == 0 and f"{n} runs finished in both" in r.stdout \
                and f"{n} the same to the last bit" in r.stdout, r.stdout + r.stderr
        # the environment variable does what the option does
        r = subprocess.run(cli("run", camp, "--mode", "inprocess", "--out", tmp_path / "env"),
                           env={**os.environ, "IESP_SCHEDULER": address}, capture_output=True, text=True, timeout=900)
        assert r.returncode == 0 and f"on scheduler {address}" in r.stdout, r.stdout + r.stderr


def _launched_by(pid: int) -> list[int]:
    """The processes whose environment names ``pid`` as their launcher (a Graph's nodes)."""
    found = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if f"IESP_LAUNCHER_PID={pid}".encode() in (d / "environ").read_bytes().split(b"\0"):
                    found.append(int(d.name))
            except OSError:
                pass
    return found


def test_a_worker_killed_in_the_middle_of_a_graph_run_loses_nothing(tmp_path):
    """The worker is frozen (SIGSTOP) while it has a run in flight, then SIGKILLed: the scheduler
    gives that run to another worker; every scenario is recorded exactly once, none by the killed
    worker after its death, and the killed run's nodes stop (they watch their launcher)."""
    camp = campaign(tmp_path, {"controller": ["iesp", "none"], "mu_burst": [0.05, 0.4]})
    out = tmp_path / "out"
    with dask_cluster(tmp_path) as (address, client):
        p = subprocess.Popen(cli("run", camp, "--scheduler", address, "--out", out), stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
        try:
            pids = client.run(os.getpid)
            victim = None
            deadline = time.monotonic() + 300
            while victim is None:
                assert time.monotonic() < deadline and p.poll() is None, "no run in flight was seen"
                busy = [a for a, keys in client.processing().items() if keys]
                if busy and _launched_by(pids[busy[0]]):     # its graph's nodes are up: a run in flight
                    a = busy[0]
                    os.kill(pids[a], signal.SIGSTOP)
                    time.sleep(1.0)    # what it sent before the stop has reached the scheduler
                    if client.processing().get(a):
                        victim = a
                    else:
                        os.kill(pids[a], signal.SIGCONT)
                time.sleep(0.1)
            nodes = _launched_by(pids[victim])
            assert nodes, "the frozen worker had no graph running"
            killed_at = time.time()
            os.kill(pids[victim], signal.SIGKILL)
            stdout, _ = p.communicate(timeout=900)
        finally:
            if p.poll() is None:
                p.kill()
        assert p.returncode == 0, stdout
        got, events = rows(out)
        assert sorted(x["name"] for x in got) == sorted(f"smoke_95kmh_rr_mu{m}_{c}" for m in ("0.05", "0.4")
                                                          for c in ("iesp", "none")), got
        assert all(x["status"] == "ok" for x in got), got
        ends = [e for e in events if e["event"] == "end"]
        assert sorted(e["name"] for e in ends) == sorted(x["name"] for x in got), "a run counted twice"
        end_of = {e["name"]: e["time"] for e in ends}
        assert all(end_of[x["name"]] < killed_at for x in got if x["worker"] == victim), \
            "a result came from the killed worker after its death"
        assert len(re.findall(r"^[1-4]/4 done, ", stdout, re.M)) == 4, stdout   # progress: a line per scenario
    deadline = time.monotonic() + 30
    while any(process_start_time(n) for n in nodes) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not [n for n in nodes if process_start_time(n)], "the killed worker's nodes are still running"


def test_a_worker_with_other_code_refuses_and_nothing_is_recorded(tmp_path):
    """A worker importing a changed copy of one package (a comment added) has another code
    fingerprint: the campaign stops before any run with the worker and both fingerprints named."""
    import iesp_abs
    other = tmp_path / "other"
    shutil.copytree(Path(iesp_abs.__file__).parent, other / "iesp_abs")
    with (other / "iesp_abs" / "abs.py").open("a") as f:
        f.write("\n# a change on this worker only\n")
    env = {"PYTHONPATH": f"{other}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    camp = campaign(tmp_path, {"controller": ["iesp", "none"], "mu_burst": [0.05]})
    with dask_cluster(tmp_path, n_workers=1, env=env) as (address, client):
        worker = next(iter(client.scheduler_info()["workers"]))
        r = subprocess.run(cli("run", camp, "--mode", "inprocess", "--scheduler", address, "--out", tmp_path / "o"),
                           capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "run other code than this client" in r.stderr and worker in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    got, _ = rows(tmp_path / "o")
    assert got == []


def test_an_unreachable_scheduler_is_a_clear_error_before_any_run(tmp_path):
    import socket
    with socket.socket() as s:          # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    camp = campaign(tmp_path, {"controller": ["none"], "mu_burst": [0.05]})
    r = subprocess.run(cli("run", camp, "--mode", "inprocess", "--scheduler", address, "--out", tmp_path / "o"),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"iesp-campaign: scheduler {address}: cannot be reached" in r.stderr and "Traceback" not in r.stderr, \
        r.stderr
    got, _ = rows(tmp_path / "o")
    assert got == []
