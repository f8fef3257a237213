"""Run a scenario through the real node graph: plant, autopilot, controller, ABS and scenario, each
its own process, on a private DDS domain (``scripts/run_scenario.sh`` is this module).

The scenario file is validated before any node starts. The run's files go to
``<out>/<scenario>-<time>/``: ``params.yaml`` (every node's parameters, so the run can be repeated
node by node with ``ros2 run ... --params-file``), ``logs/<node>.log``, ``summary.json`` and
``bag/`` (every topic, recorded by the ``recorder`` node: rosbag2 with MCAP storage).
At the scenario's end the chain is stopped head first (autopilot, then plant), so that nothing is
in flight when the recorder is stopped; the recorder then closes the bag (SIGINT, drained).
Exit code: 0 when the scenario ran to its end, 1 when a node failed or the run timed out, 2 for an
invalid scenario, 4 / 5 when it ran to its end with a security alarm / a lost node among its flags
(``iesp_common.flags``: the codes, and the flags printed after the summary), 130 on Ctrl-C.
A node other than the scenario node and the plant that ends during the run (killed, crashed) is
lost, not the run's end: the run goes on without it (the ABS without the controller's command, the
plant on its fail-safe without the ABS's), and the summary names it (``lost_nodes``, and the
``node_exited:<node>`` flag beside the nodes' own ``node_lost:<node>``, which date it in simulated
time); the run's wall-clock limit (``--timeout``) still applies.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import signal
import sys
import threading
import time
from pathlib import Path

import yaml

from iesp_common import flags as flags_, graph
from iesp_common.limits import STARTUP_TIMEOUT_DEFAULT
from iesp_common.launch import DomainLease, Graph, LaunchError, describe, graph_env, parse_node

from iesp_scenario.metrics import Summary
from iesp_scenario.scenario import (STEERING_ROBOT, Scenario, ScenarioError, controller_problem, external_node,
                                    load_scenario)


def controller_node(name: str) -> tuple[str, str]:
    """(package, executable) of a scenario's controller field: a registered controller runs in
    iesp_controller's ``controller`` node (``-p controller:=NAME``), 'pkg/exe' is that node."""
    return external_node(name) or ("iesp_controller", "controller")


#: a ROS namespace as ``--namespace`` takes it ("/car1", "/fleet/car_2")
NAMESPACE = re.compile(r"^(/[A-Za-z_][A-Za-z0-9_]*)+$")


def check_namespace(namespace: str | None) -> None:
    """LaunchError naming the value unless None or a valid absolute ROS namespace."""
    if namespace is not None and not NAMESPACE.match(namespace):
        raise LaunchError(f"--namespace {namespace!r}: must be an absolute ROS namespace like /car1 "
                          f"(/ then letters, digits, _; not starting with a digit)")


def node_parameters(sc: Scenario, mode: str = "lockstep", namespace: str | None = None) -> dict:
    """The ros__parameters of every node of the scenario's graph, keyed by node name (``mode``:
    the plant's, lockstep or realtime): the run's ``params.yaml``. Nothing in it names a run's
    output (the bag, the summary: ``graph_nodes`` gives them on the command line), so the same file
    starts the run again, node by node, with outputs of its own."""
    from iesp_autopilot.autopilot_node import pedal_parameters

    tr = sc.trajectory_spec
    ctl_pkg, ctl_exe = controller_node(sc.controller)
    params = {
        "/**": {"ros__parameters": {"control_period": sc.control_period}},
        "plant": {"ros__parameters": {
            "vehicle_params_file": str(sc.car_params_file), "road": sc.road_condition, "road_mu": sc.road_mu,
            "tyre_model": sc.tyre_model,
            "integration_step": sc.integration_step, "initial_speed": sc.initial_speed,
            "initial_x": tr["x0"], "initial_y": tr["y0"], "initial_yaw": tr["psi0"],
            "max_engine_torque": -1.0 if sc.max_engine_torque is None else float(sc.max_engine_torque),
            "wait_for_events": True, "noise_seed": sc.seed, "mode": mode,   # the scenario node publishes them (maybe none)
            # no sample after the scenario's end: the bag ends there (two runs of it: the same messages)
            "end_periods": sc.n_periods,
            "end_below_speed": -1.0 if sc.stop_below_speed is None else float(sc.stop_below_speed),
            # a scenario run is a measurement: a period must not fall back to the fail-safe because
            # a loaded machine was slow (a node that dies ends the run anyway: the graph stops)
            "command_timeout": 30.0,
            # the lockstep start: every reader of the plant's topics must be matched first
            "expected_subscribers": graph.expected_subscribers("plant", graph.PLANT_GATED_TOPICS)}},
        "autopilot": {"ros__parameters": {
            **pedal_parameters(sc.pedals), **robot_parameters(sc),
            "expected_subscribers": graph.expected_subscribers("autopilot")}},
        "abs": {"ros__parameters": {"expected_subscribers": graph.expected_subscribers("abs")}},
        "recorder": {"ros__parameters": {"scenario_file": str(Path(sc.source).resolve())}},
        "scenario": {"ros__parameters": {"scenario_file": str(Path(sc.source).resolve()), "controller": sc.controller,
                                         "expected_subscribers": graph.expected_subscribers(
                                             "scenario", variants=(driver_executable(sc),))}},
    }
    if not external_node(sc.controller):
        params["controller"] = {"ros__parameters": {"controller": sc.controller,
                                                    "expected_subscribers": graph.expected_subscribers("controller")}}
    # under a namespace the nodes are /car1/plant, ...: their entries name them so
    return params if namespace is None else {k if k == "/**" else f"{namespace}/{k}": v for k, v in params.items()}


def robot_parameters(sc: Scenario) -> dict:
    """The steering robot's node parameters (``iesp_autopilot.steering_robot_node``) of a scenario
    driven by it; {} for the autopilot."""
    if sc.driver != STEERING_ROBOT:
        return {}
    return {"robot.profile": sc.steering_profile.kind, "robot.values": sc.steering_profile.values(),
            "robot.steering_ratio": float(sc.steering_ratio)}


def driver_executable(sc: Scenario) -> str:
    """The driver's executable of iesp_autopilot (its node is named ``autopilot`` either way; the
    steering robot is a variant of it in ``iesp_common.graph.VARIANTS``)."""
    return "steering_robot" if sc.driver == STEERING_ROBOT else "autopilot"


def node_commands(sc: Scenario, params_file: Path) -> list[tuple[str, str, dict]]:
    """(package, executable, parameters given on the command line) of every node of a run, in
    start order: every node reads ``params_file``; the run's outputs (the bag, the summary) go
    beside it, given on the command line (``scripts/run_scenario.sh`` and the launch file alike)."""
    ctl_pkg, ctl_exe = controller_node(sc.controller)
    out = params_file.parent
    return [("iesp_tools", "recorder", {"bag_path": str(out / "bag")}),
            ("iesp_scenario", "scenario", {"summary_file": str(out / "summary.json")}),
            ("iesp_vehicle_sim", "plant", {}), ("iesp_autopilot", driver_executable(sc), {}),
            (ctl_pkg, ctl_exe, {}), ("iesp_abs", "abs", {})]


def graph_nodes(sc: Scenario, params_file: Path, namespace: str | None = None) -> list[str]:
    """The node commands of a run (``node_commands``) as launch.Graph's node specs, under
    ``namespace`` when given (every topic of the graph is relative: /car1/vehicle/imu, ...)."""
    ns = "" if namespace is None else f" -r __ns:={namespace}"
    return [f"{pkg} {exe} --ros-args --params-file {params_file}" + "".join(f" -p {k}:={v}" for k, v in extra.items())
            + ns for pkg, exe, extra in node_commands(sc, params_file)]


#: the wall-clock limit of a graph run when none is given: this many seconds of wall time per
#: simulated second, plus every node's start-up allowance (a frozen node, SIGSTOP or a deadlock,
#: must not hang a run for ever: the plant would wait ``command_timeout`` every period)
WALL_PER_SIM_S = 20.0


def default_timeout(duration: float) -> float:
    """The default wall-clock limit [s] of a graph run of a scenario lasting ``duration`` [s]."""
    return WALL_PER_SIM_S * duration + STARTUP_TIMEOUT_DEFAULT


def prepare(scenario_path: str, out: Path, controller: str | None = None, mode: str = "lockstep",
            namespace: str | None = None) -> tuple[Scenario, Path, Path]:
    """A run's start: the scenario loaded (ScenarioError naming file, field and value), the
    controller override checked, the run directory ``out/<scenario>-<controller>-<time>-<pid>``
    made and its params.yaml written; (scenario, run directory, params file)."""
    check_namespace(namespace)
    sc = load_scenario(scenario_path)
    if controller is not None:
        why = controller_problem(controller)
        if why:
            raise ScenarioError(f"--controller {controller!r}: {why}")
        sc.controller = controller
    run_dir = out / f"{sc.name}-{sc.controller.replace('/', '_')}-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    run_dir.mkdir(parents=True)
    params_file = run_dir / "params.yaml"
    params_file.write_text(yaml.safe_dump(node_parameters(sc, mode, namespace), sort_keys=False))
    return sc, run_dir, params_file


def run(scenario_path: str, out: Path, controller: str | None = None, timeout: float | None = None,
        quiet: bool = False, domain: int | None = None, mode: str = "lockstep",
        namespace: str | None = None) -> tuple[int, Path, dict | None]:
    """Run one scenario; returns (exit code, run directory, summary or None). ``mode``: the plant's:
    ``lockstep`` (deterministic, as fast as the nodes answer) or ``realtime`` (paced to the wall
    clock with whatever commands have arrived: an ECU test bench; not bit-reproducible).
    ``namespace`` ("/car1"): every node under it; graphs under different namespaces may share a
    ``domain`` (several cars in one DDS domain, ``DomainLease``). ``timeout``: the wall-clock
    limit [s], by default :func:`default_timeout` of the scenario's duration."""
    sc, run_dir, params_file = prepare(scenario_path, out, controller, mode, namespace)
    limit = "--timeout"
    if timeout is None:
        timeout = default_timeout(sc.duration)
        limit = f"the default: {WALL_PER_SIM_S:g} s per simulated second + {STARTUP_TIMEOUT_DEFAULT:g} s"
    summary_file = run_dir / "summary.json"
    lease = DomainLease(domain, namespace=namespace)
    specs = [parse_node(n) for n in graph_nodes(sc, params_file, namespace)]
    graph = Graph(specs, graph_env(lease.domain_id), run_dir / "logs", echo=None if quiet else sys.stdout)
    stop = threading.Event()
    # SIGINT / SIGTERM stop the run; on a campaign's worker (not the main thread: no handlers) the
    # run ends with the worker's process, its nodes with it (launch: IESP_LAUNCHER_PID)
    old = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)} \
        if threading.current_thread() is threading.main_thread() else {}
    if not quiet:
        print(f"run_scenario: {sc.name} ({sc.controller}) on ROS_DOMAIN_ID={lease.domain_id}, files in {run_dir}",
              flush=True)
    started = time.monotonic()
    deadline = started + timeout
    code = 0
    lost: dict = {}    # node -> (exit code, wall s into the run) of a node that ended before the run
    try:
        graph.start()
        while True:
            if graph.wait(timeout=0.1, ignore=lost):
                gone = graph.exited(ignore=lost)
                if any(name in RUN_ENDERS for name, _ in gone):
                    break
                for name, rc in gone:   # an ECU, the driver or the recorder lost: the run goes on
                    lost[name] = (rc, time.monotonic() - started)
                    print(f"run_scenario: node {name} ended (exit code {rc}) {lost[name][1]:.1f} s into the run; "
                          f"the run goes on without it", file=sys.stderr, flush=True)
                continue
            if stop.is_set():
                code = flags_.EXIT_INTERRUPTED
                break
            if time.monotonic() > deadline:
                print(f"run_scenario: timed out after {timeout:g} s ({limit}): the nodes below did not end the run",
                      file=sys.stderr)
                code = 1
                break
    finally:
        results = graph.stop(first=CHAIN_HEAD)
        lease.release()
        for s, h in old.items():
            signal.signal(s, h)
    by_name = {r.name: r for r in results}
    scen = by_name["scenario"]
    if code == 0 and not (scen.exited_by_itself and scen.returncode == 0 and summary_file.exists()):
        code = 1
    summary = json.loads(summary_file.read_text()) if summary_file.exists() else None
    # lost: ended during the run, or reported lost by the others (a frozen node, forced at the stop)
    lost_names = set(lost) | {r["name"].split(":", 1)[1] for r in (summary or {}).get("flags", [])
                              if r["kind"] == flags_.LOST_NODE}
    if code == 0:
        others = [r for r in results if r.name != "scenario" and r.name not in lost_names
                  and (r.exited_by_itself or r.failed)]
        if others:
            code = 1
    if code != 0:   # also kept with the node logs, for a quiet (campaign) run
        why = "run_scenario: the run did not complete\n" + describe(results)
        (run_dir / "logs" / "graph.txt").write_text(why + "\n")
        if not quiet:
            print(why, file=sys.stderr)
    if summary is not None and (run_dir / "bag" / "metadata.yaml").exists():
        summary["bag"] = str(run_dir / "bag")
    if summary is not None and lost_names:   # the harness's record, beside the nodes' node_lost flags
        summary["lost_nodes"] = [{"node": n, "returncode": by_name[n].returncode if n in by_name else None,
                                  "ended_during_run": n in lost,
                                  "wall_time": round(lost[n][1], 3) if n in lost else None} for n in sorted(lost_names)]
        summary["flags"] = summary.get("flags", []) + [
            {"source": "run", "name": flags_.NODE_EXITED.format(n), "kind": flags_.LOST_NODE, "count": 1,
             "first_time": None} for n in lost]
    if summary is not None:
        summary["processes"] = [{"name": r.name, "returncode": r.returncode, "peak_rss_kb": r.peak_rss_kb,
                                 "cpu_s": r.cpu_s}
                                for r in results]
    return code, run_dir, summary


#: the nodes whose end ends the run (the scenario node's, normally; the plant's on an error); any
#: other node that ends before the run is lost, and the run goes on without it (issue 21 item 3)
RUN_ENDERS = ("scenario", "plant")
#: stopped first, in this order: the chain's head, then the plant (nothing is in flight when the
#: recorder is stopped after them, so its bag holds every message published)
CHAIN_HEAD = ("autopilot", "plant")


def compare_plots(records: list, out_dir: Path) -> list:
    """The figures of several recorded runs on the same axes (``iesp-bag compare``), in ``out_dir``."""
    from .bag import analyse, open_bag, plot
    runs = [analyse(open_bag(r["bag"]), f"{r['scenario']} ({r['controller']})") for r in records if r.get("bag")]
    return plot(runs, out_dir, prefix="compare_") if len(runs) > 1 else []


def summary_of(record: dict) -> Summary:
    """The metrics Summary of a summary.json record."""
    return Summary.from_record(record["summary"])


def comparison(records: list) -> str:
    """Side-by-side table of several runs' summaries."""
    rows = [("controller", lambda r, s: r["controller"]),
            ("max |beta| [deg]", lambda r, s: f"{s.max_abs_beta_deg:.2f}"),
            ("spin", lambda r, s: f"yes, at {s.spin_time:.2f} s, {s.spin_speed * 3.6:.0f} km/h" if s.spin else "no"),
            ("heading spin", lambda r, s: f"yes, at {s.heading_spin_time:.2f} s" if s.heading_spin else "no"),
            ("road departure", lambda r, s: f"yes, at {s.departure_time:.2f} s, {s.max_departure:.2f} m"
             if s.road_departure else "no"),
            ("max trajectory error [m]", lambda r, s: f"{s.max_trajectory_error:.3f}"),
            ("mean trajectory error [m]", lambda r, s: f"{s.mean_trajectory_error:.3f}"),
            ("max yaw-rate error [deg/s]", lambda r, s: f"{s.max_yaw_rate_error_deg_s:.2f}"),
            ("final speed [km/h]", lambda r, s: f"{s.final_speed * 3.6:.1f}")]
    cols = [[r["scenario"]] + [f(r, summary_of(r)) for _, f in rows] for r in records]
    names = [""] + [name for name, _ in rows]
    widths = [max(len(x) for x in names)] + [max(len(x) for x in c) for c in cols]
    lines = []
    for i, name in enumerate(names):
        cells = [name.ljust(widths[0])] + [c[i].rjust(w) for c, w in zip(cols, widths[1:])]
        lines.append("  ".join(cells))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="run_scenario.sh", description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="+", metavar="scenario",
                    help="scenario YAML (scenarios/*.yaml); several are run one after the other and compared")
    ap.add_argument("--controller", help="override the scenario's controller: a registered one (iesp, linear, none, plug-ins) or PKG/EXE")
    ap.add_argument("--out", type=Path, default=Path("runs"), help="where run directories go (default: runs/)")
    ap.add_argument("--timeout", type=float, default=None,
                    help=f"wall-clock limit of the run in seconds (default: {WALL_PER_SIM_S:g} s per simulated second "
                         f"of the scenario + {STARTUP_TIMEOUT_DEFAULT:g} s)")
    ap.add_argument("--domain", type=int, default=None, help="ROS_DOMAIN_ID (default: a free one, leased)")
    ap.add_argument("--namespace", default=None, help="start every node under this namespace (/car1): several cars "
                    "in one domain, each its own graph (give them the same --domain)")
    ap.add_argument("--quiet", action="store_true", help="do not echo the nodes' output")
    ap.add_argument("--realtime", action="store_true",
                    help="the plant paced to the wall clock with the newest commands (default: lockstep); "
                         "/vehicle/status command_age says how old the applied commands were")
    ap.add_argument("--compare-plot", action="store_true",
                    help="after several runs, write their comparison figures (iesp-bag compare) to --plot-dir")
    ap.add_argument("--plot-dir", type=Path, default=None,
                    help="where --compare-plot writes (default: <out>/compare-<time>)")
    args = ap.parse_args(argv)
    try:
        for path in args.scenarios:   # every file is checked before the first run starts
            load_scenario(path)
    except ScenarioError as e:
        print(f"run_scenario: {e}", file=sys.stderr)
        return 2
    records, worst = [], 0
    for path in args.scenarios:
        try:
            code, run_dir, summary = run(path, args.out, args.controller, args.timeout, args.quiet, args.domain,
                                         "realtime" if args.realtime else "lockstep", args.namespace)
        except (ScenarioError, LaunchError) as e:
            print(f"run_scenario: {e}", file=sys.stderr)
            return 2
        if summary is not None:
            records.append(summary)
            print(f"\n{summary['scenario']} ({summary['controller']}): {summary_of(summary).format()}")
            print(flags_.format_flags(summary.get("flags", [])))
            if code == 0:   # completed: 4 / 5 when its flags hold a security alarm / a lost node
                code = flags_.exit_code(summary.get("flags", []))
        print(f"run files: {run_dir} (params.yaml, logs/, summary.json, bag/)", flush=True)
        if summary is not None and summary.get("bag"):
            print(f"bag: {summary['bag']}  (scripts/iesp-bag info|metrics|plot {summary['bag']})", flush=True)
        worst = worst or code
        if code == flags_.EXIT_INTERRUPTED:
            break
    if len(records) > 1:
        print("\n" + comparison(records))
    if args.compare_plot and len(records) > 1:
        out_dir = args.plot_dir or args.out / f"compare-{time.strftime('%Y%m%d-%H%M%S')}"
        try:
            files = compare_plots(records, out_dir)
        except Exception as e:   # noqa: BLE001 - the runs are done; say why the figures are not
            print(f"run_scenario: comparison plots not written: {type(e).__name__}: {e}", file=sys.stderr)
            return worst or 1
        print(f"\ncomparison plots in {out_dir}:\n" + "\n".join(f"  {f}" for f in files), flush=True)
    return worst


if __name__ == "__main__":
    sys.exit(main())
