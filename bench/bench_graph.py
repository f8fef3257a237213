"""What the node graph costs, all measured in this one run (no assertions: it prints figures).

1. The DDS limit: median round-trip time of a message between two rclpy processes on this machine
   (this process <-> an echo node), reliable keep-all as in the lockstep chain; once with rclpy's
   SingleThreadedExecutor at both ends and once with the graph's DirectExecutor. And the CPU cost
   of one publish to 0 and to 3 subscriber processes, back to back and after 2 ms of idling (as
   a lockstep node publishes: after a wait), which is what the chain's CPU per period is made of.
2. The full graph in lockstep (plant, autopilot, IESP, ABS, scenario, recorder, each its own
   process) on the paper's headline scenario: real-time factor over the stepping phase (wall-clock
   receive times of the first and last ground-truth sample in the run's bag), and that factor as a
   fraction of the limit of the chain's hops: per period the plant -> autopilot -> IESP -> ABS ->
   plant chain makes 4 sequential one-way hops, so at best T / (4 * RTT/2) times real time (RTT
   with the DirectExecutor: the lower, stricter one; the graph's nodes use it unless IESP_EXECUTOR=rclpy). Then the CPU time each node process used per
   period while stepping (the run minus a shorter run of the same scenario): the chain is
   (nearly) sequential, so T / (the chain nodes' CPU per period) is about what the graph can
   reach, whatever the number of cores.
3. The graph's skeleton (``skeleton_graph.py``): the same lockstep processes and topics with no
   computation at all (real ``LockstepEcu`` nodes answering each sample with default messages,
   the real recorder): the real-time factor the message pattern alone allows here, for a bare
   ring of the chain's 4 hops (one message each, no recorder), for the shipped topics, and for a
   one-sensor-frame contract. The full graph's factor over the shipped topics' skeleton is the
   share of the time that is not the cores.
4. The in-process mode on the same scenario: real-time factor and peak RSS.
5. Peak RSS of every node process of the graph run.
6. The real-time mode (``run_scenario.sh --realtime``): the same scenario with the plant paced to
   the wall clock and the recorder on; from the bag's ``/vehicle/status`` ``command_age``, the share
   of control periods in which the plant applied the commands answering the sample it stepped from
   (age 0), and the p50 / p99 / max age, over the stepping phase.

Run inside the workspace environment: source scripts/env.sh; python bench/bench_graph.py
"""
import argparse
import platform
import resource
import statistics
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
HEADLINE = ROOT / "scenarios" / "paper_bend100_rr_burst_iesp.yaml"
#: the lockstep chain's nodes (each waits for the one before it within a period)
CHAIN = ("plant", "autopilot", "iesp", "abs")
SHORT = 8.0  # [s] simulated by the short run that measures start-up CPU
SKELETON_PERIODS = 3000  # samples per skeleton run (start-up is not timed)
SKELETON_REPEATS = 3     # runs of each skeleton pattern


@contextmanager
def echo_peers(n_echoes: int, direct: bool = True):
    """``n_echoes`` echo nodes (tests/integration/echo_node.py: /rt/in/<T> -> /rt/out/<T>), each its
    own process, on a leased domain, and a local node to talk to them: yields (node, executor)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from iesp_common.launch import DomainLease, Graph, graph_env, parse_node
    from iesp_common.ros import DirectExecutor

    echo = ROOT / "tests" / "integration" / "echo_node.py"
    with DomainLease() as lease, tempfile.TemporaryDirectory() as logs:
        g = Graph([parse_node(f"cmd(echo): {sys.executable} {echo}{' --direct' if direct else ''}")
                   for _ in range(n_echoes)], graph_env(lease.domain_id), Path(logs)).start()
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        node = rclpy.create_node("bench_ping", context=ctx)
        ex = (DirectExecutor if direct else SingleThreadedExecutor)(context=ctx)
        ex.add_node(node)
        try:
            yield node, ex
        finally:
            ex.shutdown()
            node.destroy_node()
            ctx.try_shutdown()
            g.stop()


def wait_matched(ex, pub, subscribers, sub=None):
    deadline = time.monotonic() + 60
    while (pub.get_subscription_count() < subscribers or (sub is not None and sub.get_publisher_count() < 1)) \
            and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.02)


def dds_round_trip(n: int = 2000, warmup: int = 200, direct: bool = True) -> list:
    from iesp_common.ros import CHAIN_QOS
    from iesp_msgs.msg import WheelSpeeds

    with echo_peers(1, direct) as (node, ex):
        got = []
        pub = node.create_publisher(WheelSpeeds, "/rt/in/WheelSpeeds", CHAIN_QOS)
        sub = node.create_subscription(WheelSpeeds, "/rt/out/WheelSpeeds", lambda m: got.append(time.perf_counter()), CHAIN_QOS)
        wait_matched(ex, pub, 1, sub)
        rtts = []
        for i in range(n + warmup):
            k = len(got)
            t0 = time.perf_counter()
            pub.publish(WheelSpeeds(omega=[float(i)] * 4))
            while len(got) == k:
                ex.spin_once(timeout_sec=1.0)
            if i >= warmup:
                rtts.append(got[-1] - t0)
    return rtts


def publish_cost(subscribers: int, gap: float, n: int = 1000) -> float:
    """Median CPU time of this process (all its threads) per publish of a WheelSpeeds to
    ``subscribers`` other processes, with ``gap`` seconds of sleep before each publish (the
    lockstep chain's pattern: a node idles between its messages) [s]."""
    from iesp_common.ros import CHAIN_QOS
    from iesp_msgs.msg import WheelSpeeds

    with echo_peers(subscribers) as (node, ex):
        pub = node.create_publisher(WheelSpeeds, "/rt/in/WheelSpeeds", CHAIN_QOS)
        wait_matched(ex, pub, subscribers)
        time.sleep(0.5)
        msg, costs = WheelSpeeds(omega=[1.0] * 4), []
        for _ in range(n):
            if gap > 0.0:
                time.sleep(gap)
            c0 = time.process_time()
            pub.publish(msg)
            costs.append(time.process_time() - c0)
    return statistics.median(costs)


def graph_run(scenario: Path, out: Path, mode: str = "lockstep"):
    from mcap.reader import make_reader
    from iesp_tools.run import run

    code, run_dir, record = run(str(scenario), out, quiet=True, mode=mode)
    if code != 0:
        raise SystemExit(f"bench_graph: the graph run failed (code {code}); logs in {run_dir}/logs")
    end_ns = round(record["summary"]["duration"] * 1e9)   # the chain runs on a little after the end
    stamps = []
    for path in sorted((run_dir / "bag").glob("*.mcap")):
        with open(path, "rb") as f:
            for _schema, _channel, msg in make_reader(f).iter_messages(topics=["/vehicle/ground_truth"]):
                if msg.log_time <= end_ns:
                    stamps.append((msg.log_time, msg.publish_time))
    stamps.sort()
    sim = (stamps[-1][0] - stamps[0][0]) * 1e-9
    wall = (stamps[-1][1] - stamps[0][1]) * 1e-9
    return sim, wall, record, run_dir


def command_ages(run_dir: Path, end_ns: int) -> list:
    """``command_age`` of every ``/vehicle/status`` in the run's bag up to ``end_ns`` (sample 0's
    status, before any step, excluded)."""
    from iesp_tools import bag as B
    b = B.open_bag(run_dir / "bag")
    return [m.decode().command_age for m in b.messages(["/vehicle/status"]) if 0 < m.log_time <= end_ns]


def cpu_by_node(record) -> dict:
    return {p["name"]: p["cpu_s"] for p in record.get("processes", []) if p["cpu_s"] is not None}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--round-trips", type=int, default=2000)
    args = ap.parse_args()
    from iesp_common.ros import executor_choice
    from iesp_tools.inprocess import run_scenario
    from iesp_scenario.scenario import load_scenario

    print(f"bench_graph on {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"python {platform.python_version()}, {platform.platform()}")
    for direct in (False, True):
        rtts = dds_round_trip(args.round_trips, direct=direct)
        rtt = statistics.median(rtts)
        print(f"DDS round trip between two rclpy processes, {'DirectExecutor' if direct else 'SingleThreadedExecutor'} "
              f"at both ends: median {rtt * 1e6:.0f} us, p90 {sorted(rtts)[int(0.9 * len(rtts))] * 1e6:.0f} us over "
              f"{len(rtts)} (reliable, keep all)")

    costs = {(k, gap): publish_cost(k, gap) for k in (0, 3) for gap in (0.0, 0.002)}
    print("one publish of a WheelSpeeds (DirectExecutor), median CPU of the publishing process: "
          + "; ".join(f"{k} subscriber processes: {costs[k, 0.0] * 1e6:.0f} us back to back, "
                      f"{costs[k, 0.002] * 1e6:.0f} us after 2 ms idle" for k in (0, 3))
          + " (the chain's nodes idle between messages)")

    sc = load_scenario(HEADLINE)
    T = sc.control_period
    limit = T / (4 * rtt / 2)
    with tempfile.TemporaryDirectory() as out:
        sim, wall, record, _ = graph_run(HEADLINE, Path(out))
        # the same run cut short: the difference of the CPU times is the stepping's, start-up excluded
        short = Path(out) / "short.yaml"
        doc = yaml.safe_load(HEADLINE.read_text())
        doc["end"]["duration"] = SHORT
        short.write_text(yaml.safe_dump(doc))
        sim_short, _, record_short, _ = graph_run(short, Path(out))
    rtf = sim / wall
    executor = ("DirectExecutor (the default; IESP_EXECUTOR=rclpy for rclpy's)" if executor_choice() == "direct"
                else "rclpy's SingleThreadedExecutor (IESP_EXECUTOR=rclpy)")
    print(f"full graph, lockstep, {HEADLINE.name}, nodes spinning with {executor}: {sim:.2f} s simulated in "
          f"{wall:.2f} s of stepping: real-time factor {rtf:.2f}")
    print(f"  DDS-bound limit: T / (4 hops x RTT/2) = {T * 1e3:g} ms / {2 * rtt * 1e3:.2f} ms = {limit:.1f} x real time; "
          f"the graph reaches {100 * rtf / limit:.0f} % of it")
    cpu, cpu_short = cpu_by_node(record), cpu_by_node(record_short)
    periods = (sim - sim_short) / T
    print(f"  per node process: peak RSS; CPU time per period of {T * 1e3:g} ms while stepping (the {sim:g} s run "
          f"minus a {sim_short:g} s one)")
    chain_cpu = 0.0
    for p in record.get("processes", []):
        if p["name"] not in cpu or p["name"] not in cpu_short:
            print(f"  {p['name']:<10} n/a (exited before the stop)")
            continue
        per = (cpu[p["name"]] - cpu_short[p["name"]]) / periods
        chain_cpu += per if p["name"] in CHAIN else 0.0
        print(f"  {p['name']:<10} {p['peak_rss_kb'] / 1024:4.0f} MiB (target <= 150)  {per * 1e6:6.0f} us/period"
              + ("  (chain)" if p["name"] in CHAIN else ""))
    print(f"  the chain's nodes ({', '.join(CHAIN)}) use {chain_cpu * 1e6:.0f} us of CPU per period "
          f"({100 * chain_cpu / T:.0f} % of T): were they strictly one after another, T / that = {T / chain_cpu:.1f} x "
          f"real time on any number of cores; measured {rtf:.2f} x (a node starts on its first input while the one "
          f"before it still publishes)")

    from skeleton_graph import skeleton_run
    n = SKELETON_PERIODS
    runs = {"ring": [], "graph": [], "one_frame": []}
    for _ in range(SKELETON_REPEATS):     # interleaved: the machine's speed drifts between runs
        for name, got in runs.items():
            got.append(skeleton_run(name, n, T, recorder=name != "ring"))
    ring, shipped, lean = (statistics.median(runs[k]) for k in ("ring", "graph", "one_frame"))

    def spread(name):
        return f"median of {len(runs[name])}, {min(runs[name]):.2f}-{max(runs[name]):.2f}"

    print(f"the graph's skeleton (skeleton_graph.py: the same nodes' framework, topics and recorder, no computation), "
          f"{n} periods of {T * 1e3:g} ms per run:")
    print(f"  ring of the chain's 4 hops, one message each, no recorder: {ring:.2f} x real time ({spread('ring')}; "
          f"{T / ring / 4 * 1e6:.0f} us per hop, where the DDS-bound limit above assumes {rtt / 2 * 1e6:.0f})")
    print(f"  the shipped topics (10 per period, all recorded): {shipped:.2f} x real time ({spread('graph')}); the full "
          f"graph's {rtf:.2f} x is {100 * rtf / shipped:.0f} % of it (target 90 %): the rest of the time is the cores and the nodes' own work")
    print(f"  one sensor frame instead of IMU + wheel speeds + steering, no /clock, status or diagnostics "
          f"(5 topics): {lean:.2f} x real time ({spread('one_frame')}), x{lean / shipped:.2f} of the shipped topics")

    with tempfile.TemporaryDirectory() as out:
        sim_rt, wall_rt, record_rt, run_dir = graph_run(HEADLINE, Path(out), mode="realtime")
        ages = sorted(command_ages(run_dir, round(sc.duration * 1e9)))
    if ages:
        def pct(q):
            return ages[min(len(ages) - 1, int(q * len(ages)))]
        current = sum(a == 0 for a in ages) / len(ages)
        print(f"real-time mode, {HEADLINE.name}, recorder on: {sim_rt:.2f} s simulated in {wall_rt:.2f} s "
              f"(x{sim_rt / wall_rt:.3f}); over {len(ages)} periods the plant applied the current sample's commands "
              f"in {100 * current:.2f} % (target 99.9 %); command age p50 {pct(0.5) * T * 1e3:g} ms, "
              f"p99 {pct(0.99) * T * 1e3:g} ms, max {ages[-1] * T * 1e3:g} ms; max |beta| "
              f"{record_rt['summary']['max_abs_beta_deg']:.2f} deg (lockstep: {record['summary']['max_abs_beta_deg']:.2f})")
    else:
        print("real-time mode: no /vehicle/status in the bag")

    run_scenario(sc, record=False)   # a process's first run also loads numba and its cache
    res = max((run_scenario(sc, record=False) for _ in range(3)), key=lambda r: r.real_time_factor)
    rss_self = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"in-process mode, same scenario (best of 3 after a first run): {res.summary.duration:.1f} s in "
          f"{res.wall_time:.2f} s: real-time factor "
          f"{res.real_time_factor:.1f} (target 100); peak RSS of this process {rss_self:.0f} MiB")
    print(f"in-process vs graph: {res.real_time_factor / rtf:.1f} x faster; same summary: "
          f"{abs(res.summary.max_abs_beta_deg - record['summary']['max_abs_beta_deg']) == 0.0}")


if __name__ == "__main__":
    main()
