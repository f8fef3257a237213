"""Run every benchmark of bench/ once and write bench/results.md with the machine's description.

`make bench` runs this. Each benchmark prints ratios measured in its own run; nothing here asserts
on time (the machines are shared and noisy: quote figures with their machine and date).
"""
import datetime
import os
import platform
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHES = ["bench_fuzzy.py", "bench_plant.py", "bench_abs.py", "bench_pilot.py", "bench_graph.py", "bench_campaign.py", "bench_peer.py"]


def machine() -> str:
    cpu = "unknown cpu"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        mem = next(int(l.split()[1]) for l in open("/proc/meminfo") if l.startswith("MemTotal")) / 2**20
    except (OSError, StopIteration):
        mem = float("nan")
    return (f"{platform.machine()}, {cpu}, {os.cpu_count()} CPUs, {mem:.0f} GiB, {platform.platform()}, "
            f"Python {platform.python_version()}")


def main():
    out = ["# Benchmark results\n", f"{datetime.datetime.now().isoformat(timespec='seconds')} on {machine()}\n",
           "Each section is one benchmark's output, measured in one run.\n"]
    worst = 0
    for name in BENCHES:
        print(f"== {name}", flush=True)
        before, t0 = os.getloadavg()[0], datetime.datetime.now()
        r = subprocess.run([sys.executable, str(HERE / name)], capture_output=True, text=True)
        print(r.stdout + r.stderr, flush=True)
        # the shared machine's load beside each figure: a benchmark run beside other work reads slower
        load = (f"{t0.strftime('%H:%M:%S')}-{datetime.datetime.now().strftime('%H:%M:%S')}, load average "
                f"(1 min) {before:.1f} at the start, {os.getloadavg()[0]:.1f} at the end, on {os.cpu_count()} CPUs")
        out.append(f"## {name}\n\n{load}\n\n```\n{(r.stdout + (r.stderr if r.returncode else '')).strip()}\n```\n")
        worst = worst or r.returncode
    (HERE / "results.md").write_text("\n".join(out))
    print(f"written: {HERE / 'results.md'}")
    return worst


if __name__ == "__main__":
    sys.exit(main())
