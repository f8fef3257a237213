"""Campaign throughput, measured in this one run (no assertions: it prints figures).

A slice of the paper's campaign (campaigns/paper.yaml's base scenario; FL and RR bursts at
mu_burst 0.05, straight at 130 km/h and the 100 m bend at 95 km/h, IESP and no control: 8
scenarios) is run by ``iesp-campaign`` with 1 and then 2 workers, in the graph mode (every node
its own process over DDS) and in the in-process mode. Printed: scenarios per minute, simulated
seconds per wall-clock second, the speed-up from 1 to 2 workers, and what that makes of the whole
paper campaign (660 scenarios; its simulated time summed from the scenario files' durations, an
upper bound: a run can end earlier). Then whether the graph's and the in-process mode's results
of the slice are the same to the last bit. Last, the whole paper campaign (660 runs) in-process
with 1 and 2 workers (the issue-16 target: <= 90 s with 2), and its results against the kept ones
of campaigns/results/paper/ (graph mode, an earlier code version): the same spin verdict in every
run and every metric of a non-spinning run within 1e-6 relative (``iesp-campaign compare --rtol``).
Issue 19's ratios, in the same run: the paper campaign's runs one after another in this process
(no Dask; measured before and after the Dask runs, to show the machine's noise) against the
embedded Dask cluster with 1 worker (target: >= 95 % of the plain loop's runs/min), 1 -> 2
workers (target >= 1.8x), and 2 workers behind an external ``dask scheduler``; and the machine's
own ceiling for two workers without Dask: two plain processes at once, each half the runs (what
1 -> 2 workers can give at most here, whatever the scheduler).

Run inside the workspace environment: source scripts/env.sh; python bench/bench_campaign.py
"""
import io
import os
import sqlite3
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "campaigns" / "paper.yaml"
SLICE = {"burst_wheel": ["FL", "RR"], "mu_burst": [0.05], "trajectory": ["straight", "bend100"],
         "speed_kmh": {"straight": [130], "bend100": [95]}, "controller": ["iesp", "none"]}


def run(campaign: Path, out: Path, workers: int, mode: str, scheduler: str | None = None):
    from iesp_tools.campaign import run_campaign

    t0 = time.perf_counter()
    code = run_campaign(campaign, out, workers=workers, mode=mode, stream=io.StringIO(), scheduler=scheduler)
    wall = time.perf_counter() - t0
    if code != 0:
        raise SystemExit(f"bench_campaign: the {mode} campaign with {workers} worker(s) failed (code {code}); see {out}")
    with sqlite3.connect(out / "results.sqlite") as db:
        n, sim = db.execute("SELECT count(*), sum(duration) FROM results WHERE status = 'ok'").fetchone()
    return n, sim, wall


def plain_loop(items, out: Path) -> float:
    """The campaign's runs one after another in this process (campaign.run_one, no Dask, no
    database): runs per minute."""
    from iesp_tools.campaign import run_one, write_scenarios

    write_scenarios(items, out)
    t0 = time.perf_counter()
    for it in items:
        run_one({"mode": "inprocess", "truth": False, "path": str(it.path), "runs_dir": str(out), "timeout": None})
    return 60 * len(items) / (time.perf_counter() - t0)


def plain_processes(items, out: Path, n: int = 2) -> float:
    """The machine's own ceiling for n workers, no Dask: n plain processes at once, each running
    every n-th of the runs one after another (``--plain-part``, as :func:`plain_loop`); runs per
    minute from the first start to the last end (each process's imports and compiled-core loading
    included, as a Dask worker's are)."""
    from iesp_tools.campaign import write_scenarios

    write_scenarios(items, out)
    parts = [[str(it.path) for it in items[i::n]] for i in range(n)]
    t0 = time.perf_counter()
    procs = [subprocess.Popen([sys.executable, __file__, "--plain-part", str(out), *part]) for part in parts]
    for p in procs:
        if p.wait(timeout=3600) != 0:
            raise SystemExit(f"bench_campaign: a plain process failed (code {p.returncode})")
    return 60 * len(items) / (time.perf_counter() - t0)


def plain_part(out: str, paths: list) -> None:
    """One of :func:`plain_processes`'s processes."""
    from iesp_tools.campaign import run_one

    for path in paths:
        run_one({"mode": "inprocess", "truth": False, "path": path, "runs_dir": out, "timeout": None})


@contextmanager
def external_cluster(tmp: Path, workers: int):
    """``dask scheduler`` and ``workers`` one-thread ``dask worker`` processes on 127.0.0.1; yields
    the scheduler's address."""
    sfile = tmp / "scheduler.json"
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port",
                               "0", "--dashboard-address", ":0", "--scheduler-file", str(sfile)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        while not sfile.exists():
            time.sleep(0.1)
        procs += [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(sfile),
                                    "--nthreads", "1", "--host", "127.0.0.1"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for _ in range(workers)]
        from distributed import Client
        with Client(scheduler_file=str(sfile), timeout=60) as c:
            c.wait_for_workers(workers, timeout=120)
            address = c.scheduler.address
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
            p.wait()


def main():
    from iesp_tools.campaign import compare, load_campaign

    _, paper_items = load_campaign(PAPER)
    paper_sim = sum(it.data["end"]["duration"] for it in paper_items)
    print(f"bench_campaign on {os.cpu_count()} CPUs: a slice of {PAPER.name} ({', '.join(f'{k}={v}' for k, v in SLICE.items())})")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        camp = tmp / "slice.yaml"
        paper = yaml.safe_load(PAPER.read_text())
        camp.write_text(yaml.safe_dump({"name": "slice", "base": str((PAPER.parent / paper["base"]).resolve()),
                                        "vary": SLICE}))
        for mode in ("graph", "inprocess"):
            rate = {}
            for workers in (1, 2):
                n, sim, wall = run(camp, tmp / f"{mode}-{workers}", workers, mode)
                rate[workers] = sim / wall
                print(f"{mode:<9} {workers} worker(s): {n} scenarios ({sim:.0f} s simulated) in {wall:.1f} s: "
                      f"{60 * n / wall:5.1f} scenarios/min, {sim / wall:5.1f} simulated s per s")
            print(f"{mode:<9} 1 -> 2 workers: x{rate[2] / rate[1]:.2f}; the paper's campaign ({len(paper_items)} "
                  f"scenarios, at most {paper_sim:.0f} s simulated) would take about {paper_sim / rate[2] / 60:.0f} min "
                  f"with 2 workers")
        print("graph vs in-process (iesp-campaign compare): ", end="")
        compare(tmp / "graph-2", tmp / "inprocess-2")
        plain = [plain_loop(paper_items, tmp / "plain")]
        per_min = {}
        for workers in (1, 2):
            n, sim, wall = run(PAPER, tmp / f"paper-{workers}", workers, "inprocess")
            per_min[workers] = 60 * n / wall
            print(f"the paper's campaign in-process, {workers} worker(s): {n} runs ({sim:.0f} s simulated) in "
                  f"{wall:.1f} s: {sim / wall:.0f} simulated s per s" + (" (target <= 90 s)" if workers == 2 else ""))
        with external_cluster(tmp, 2) as address:
            n, sim, wall = run(PAPER, tmp / "paper-ext-2", 2, "inprocess", scheduler=address)
            per_min["ext"] = 60 * n / wall
            print(f"the same through an external scheduler (dask scheduler + 2 dask workers on 127.0.0.1): {n} runs "
                  f"in {wall:.1f} s")
        plain.append(plain_loop(paper_items, tmp / "plain"))
        ceiling = plain_processes(paper_items, tmp / "plain-2")
        p = sum(plain) / 2
        print(f"issue 19: one plain process, the runs one after another (run_one, no Dask): {plain[0]:.0f} and "
              f"{plain[1]:.0f} runs/min (before and after the Dask runs: the machine's noise); embedded Dask, 1 "
              f"worker: {per_min[1]:.0f} runs/min = {per_min[1] / p:.1%} of the plain loop (target >= 95 %); "
              f"1 -> 2 workers x{per_min[2] / per_min[1]:.2f} (target >= 1.8); external scheduler, 2 workers: "
              f"x{per_min['ext'] / per_min[1]:.2f} of 1 embedded worker")
        print(f"issue 19, the machine's own ceiling: two plain processes at once (no Dask, each half the runs): "
              f"{ceiling:.0f} runs/min = x{ceiling / p:.2f} of one plain process (Dask 1 -> 2 workers: "
              f"x{per_min[2] / per_min[1]:.2f}; Dask 2 workers = {per_min[2] / ceiling:.1%} of the two plain processes)")
        print("against the kept results (iesp-campaign compare --rtol 1e-6 campaigns/results/paper): ", end="")
        compare(ROOT / "campaigns" / "results" / "paper", tmp / "paper-2", rtol=1e-6)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--plain-part"]:
        plain_part(sys.argv[2], sys.argv[3:])
    else:
        main()
