"""A tiny campaign through the node graph: 2 workers at once, each run on its own leased domain;
every graph summary equals the in-process summary of the same scenario file to the last bit (two
runs whose topics crossed could not), the runs overlapped in time, and a campaign killed mid-way
resumes without running a finished scenario again."""
import math
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import yaml

from conftest import HERE
from campaign_waits import kill_after_first_result
from iesp_tools.inprocess import run_scenario
from iesp_scenario.scenario import load_scenario

ROOT = HERE.parents[1]
BASE = ROOT / "campaigns" / "smoke_base.yaml"


def tiny(d, vary):
    """Campaign 'tiny' (the smoke base, ``vary``) written to ``d``/tiny.yaml."""
    d.mkdir(parents=True, exist_ok=True)
    p = d / "tiny.yaml"
    p.write_text(yaml.safe_dump({"name": "tiny", "base": str(BASE), "timeout": 300, "vary": vary}))
    return p


def cli(*args):
    return [sys.executable, "-m", "iesp_tools.campaign", *map(str, args)]


def results(out):
    with sqlite3.connect(out / "results.sqlite") as db:
        db.row_factory = sqlite3.Row
        return [dict(r) for r in db.execute("SELECT * FROM results")], \
            [dict(r) for r in db.execute("SELECT * FROM events ORDER BY time")]


def test_two_concurrent_graph_runs_do_not_cross_talk(tmp_path):
    out = tmp_path / "c"
    # different controllers and bursts: crossed topics would change both runs' numbers
    r = subprocess.run(cli("run", tiny(tmp_path, {"controller": ["iesp", "none"], "mu_burst": [0.05]}),
                           "--workers", 2, "--out", out), capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    rows, events = results(out)
    assert len(rows) == 2 and all(x["status"] == "ok" and x["mode"] == "graph" for x in rows)
    # every run is submitted at once (the 'start' events): a run's start on its worker is at the
    # latest its result's arrival less its wall time
    ends = {e["name"]: e["time"] for e in events if e["event"] == "end"}
    starts = {x["name"]: ends[x["name"]] - x["wall_time"] for x in rows}
    assert max(starts.values()) < min(ends.values()), "the two runs did not overlap"
    assert len({x["worker"] for x in rows}) == 2, "one worker made both runs"
    for x in rows:
        sc = load_scenario(out / "scenarios" / f"{x['name']}.yaml")
        ref = run_scenario(sc, record=False).summary.as_dict()
        for k, v in ref.items():
            got = x[k]
            assert (got is None and math.isnan(v)) or got == v, f"{x['name']}: graph {k} = {got!r}, in-process {v!r}"
        assert x["run_dir"].startswith(str(out / "runs")) and (Path(x["run_dir"]) / "summary.json").is_file()
    # the same campaign in-process, compared with the CLI users have for it
    r = subprocess.run(cli("run", tmp_path / "tiny.yaml", "--mode", "inprocess", "--out", tmp_path / "i"),
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    r = subprocess.run(cli("compare", out, tmp_path / "i"), capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "2 runs finished in both" in r.stdout and "2 the same to the last bit" in r.stdout, \
        r.stdout + r.stderr


def test_graph_campaign_killed_mid_way_resumes(tmp_path):
    out = tmp_path / "c"
    camp = tiny(tmp_path, {"controller": ["iesp", "none"], "mu_burst": [0.05, 0.4]})   # 4 runs
    p = subprocess.Popen(cli("run", camp, "--workers", 2, "--out", out), stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    try:
        # the margin: after the first result (or the first two, run side by side), two more runs
        # of the graph, several seconds each, remain to be done
        killed = kill_after_first_result(p, out, signal.SIGTERM, 600)
        text = p.communicate(timeout=120)[0]
    finally:
        p.kill()
    assert killed, f"the campaign ended (code {p.returncode}) before its first result could be seen:\n{text}"
    assert p.returncode == 130, text
    rows, _ = results(out)
    first = {x["name"] for x in rows if x["status"] == "ok"}
    assert 1 <= len(first) < 4, text
    r = subprocess.run(cli("run", camp, "--workers", 2, "--out", out), capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"{len(first)} already done, {4 - len(first)} to run" in r.stdout
    rows, events = results(out)
    assert len(rows) == 4 and all(x["status"] == "ok" for x in rows)
    second = events[-1]["session"]
    assert not {e["name"] for e in events if e["session"] == second} & first    # nothing run twice
    ends = [e["name"] for e in events if e["event"] == "end"]
    assert sorted(ends) == sorted(set(ends))                                     # each finished once
    # no node left running from the killed campaign: its nodes stop themselves once their launcher
    # (the killed campaign's worker) is gone (launch.watch_launcher), within 30 s as in test_cluster
    deadline = time.monotonic() + 30
    while True:
        left = subprocess.run(["pgrep", "-af", str(out / "runs")], capture_output=True, text=True,
                              timeout=30).stdout.splitlines()
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.5)
    assert not left, left
