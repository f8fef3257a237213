"""Start a node graph as separate processes on a private DDS domain, and stop all of it cleanly.

ROS-free (standard library only): used by ``scripts/run_graph.sh`` and by the integration-test
harness, so that the tests exercise exactly what a user runs.

* Each node runs in its own process group (``start_new_session``). Stopping sends SIGINT to one
  group at a time (the next once it has exited: see ``Graph.stop``), then SIGTERM, then SIGKILL
  to what is left, each after a grace period. Signalling the group, not
  the PID, matters: ``ros2 run`` does not forward SIGINT to the node it starts (measured on a
  Jazzy install), and a node may have children of its own.
* A node is given as ``"PKG EXE [ARGS...]"``. It is started with ``ros2 run PKG EXE`` where the
  ``ros2`` command exists, and otherwise with the very same installed executable
  ``<prefix>/lib/PKG/EXE`` found through ``AMENT_PREFIX_PATH``. ``"cmd: PROGRAM [ARGS...]"``
  starts any other program the same way (a node written in another language, a test double);
  ``"cmd(LABEL): ..."`` gives it a name in the logs.
* When any node exits, the others are stopped. The graph failed if a node exited on its own
  with a non-zero code, or did not stop on SIGINT within the grace period.
* A node started by a ``Graph`` stops when the graph's process dies without stopping it (a
  campaign worker SIGKILLed, the OOM killer): its environment names the launcher
  (``IESP_LAUNCHER_PID``) and the node watches it (:func:`watch_launcher`, started by the nodes'
  common start-up, ``iesp_common.ros.start_node``), stopping itself with SIGTERM when it is gone.
* The DDS domain is leased: ``DomainLease`` takes a ROS_DOMAIN_ID in 1..101 that no other
  lease on this machine holds (an ``flock`` on a file in the temp directory, released by the
  kernel when the holder dies), so two graphs on one machine never see each other's topics.
"""

from __future__ import annotations

import argparse
import fcntl
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

#: ROS_DOMAIN_IDs handed out by DomainLease: Fast DDS on Linux can use 0..101 without clashing
#: with the ephemeral port range (ROS 2 docs, "The ROS_DOMAIN_ID"); 0 is the shared default.
DOMAIN_IDS = range(1, 102)
#: exit codes of a node that stopped because we asked it to (SIGINT / SIGTERM)
_CLEAN_STOP_CODES = {0, -signal.SIGINT, 128 + signal.SIGINT, -signal.SIGTERM, 128 + signal.SIGTERM}


#: the environment variable naming the process that started a node (Graph), for watch_launcher
LAUNCHER_PID_ENV = "IESP_LAUNCHER_PID"
#: s between two looks at the launcher
LAUNCHER_POLL_S = 0.5


def process_start_time(pid: int) -> str | None:
    """A process's start time (field 22 of /proc/PID/stat: a reused PID has another), or None when
    there is no such process or it is a zombie (dead, not yet reaped); where /proc is missing,
    "alive" while signal 0 reaches it."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            fields = f.read().rsplit(b")", 1)[1].split()
        return None if fields[0] == b"Z" else fields[19].decode()
    except FileNotFoundError:
        if os.path.isdir("/proc"):
            return None
        try:
            os.kill(pid, 0)
            return "alive"
        except ProcessLookupError:
            return None
        except PermissionError:
            return "alive"


def watch_launcher(environ=None) -> threading.Thread | None:
    """When ``IESP_LAUNCHER_PID`` is set (a node started by a Graph): a daemon thread that sends
    this process SIGTERM (its normal stop) once that process is gone. None when it is not set."""
    environ = os.environ if environ is None else environ
    try:
        pid = int(environ.get(LAUNCHER_PID_ENV, ""))
    except ValueError:
        return None
    born = process_start_time(pid)

    def watch():
        while born is not None and process_start_time(pid) == born:
            time.sleep(LAUNCHER_POLL_S)
        os.kill(os.getpid(), signal.SIGTERM)

    t = threading.Thread(target=watch, name="launcher-watch", daemon=True)
    t.start()
    return t


class LaunchError(RuntimeError):
    """A graph could not be started (unknown package or executable, bad node spec)."""


@dataclass
class NodeSpec:
    """One process of the graph: a label for logs and the command line."""

    name: str
    argv: list[str]


def find_executable(pkg: str, exe: str, env: dict | None = None) -> Path:
    """The installed ``<prefix>/lib/<pkg>/<exe>`` of ``pkg`` on AMENT_PREFIX_PATH."""
    env = os.environ if env is None else env
    prefixes = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in prefixes:
        path = Path(prefix) / "lib" / pkg / exe
        if path.is_file() and os.access(path, os.X_OK):
            return path
    known = any((Path(p) / "share" / "ament_index" / "resource_index" / "packages" / pkg).exists() for p in prefixes)
    if known:
        raise LaunchError(f"package {pkg!r} has no executable {exe!r}")
    raise LaunchError(
        f"package {pkg!r} not found on AMENT_PREFIX_PATH ({len(prefixes)} prefixes); "
        "has the workspace been built (make test, or scripts/setup.sh) and scripts/env.sh sourced?"
    )


_CMD_SPEC = re.compile(r"^cmd(\((?P<label>[\w.-]+)\))?:")


def parse_node(text: str, env: dict | None = None) -> NodeSpec:
    """A NodeSpec from ``"PKG EXE [ARGS...]"`` or ``"cmd: PROGRAM [ARGS...]"`` (``"cmd(LABEL): ..."``
    names the process in logs; the default label is the executable's name)."""
    env = os.environ if env is None else env
    cmd = _CMD_SPEC.match(text)
    if cmd:
        argv = shlex.split(text[cmd.end():])
        if not argv:
            raise LaunchError(f"empty command in node spec {text!r}")
        return NodeSpec(cmd.group("label") or Path(argv[0]).name, argv)
    words = shlex.split(text)
    if len(words) < 2:
        raise LaunchError(f"node spec {text!r}: expected 'PKG EXE [ARGS...]' or 'cmd: PROGRAM [ARGS...]'")
    pkg, exe, args = words[0], words[1], words[2:]
    path = find_executable(pkg, exe, env)  # fail before anything starts, with or without ros2
    ros2 = shutil.which("ros2", path=env.get("PATH"))
    argv = [ros2, "run", pkg, exe, *args] if ros2 else [str(path), *args]
    return NodeSpec(exe, argv)


class DomainLease:
    """Hold a ROS_DOMAIN_ID that no other lease on this machine holds, until released. With a
    ``namespace`` ("/car1"), graphs under different namespaces share a domain (each holds the
    domain's lock shared and its namespace's exclusively), and a graph without one never joins it."""

    def __init__(self, domain_id: int | None = None, lock_dir: str | None = None, namespace: str | None = None):
        self._dir = Path(lock_dir or os.path.join(tempfile.gettempdir(), "iesp-ros-domains"))
        self._dir.mkdir(parents=True, exist_ok=True)
        self._fds: list = []
        self.domain_id = None
        candidates = [domain_id] if domain_id is not None else self._order()
        for d in candidates:
            locks = [(f"{d}.lock", fcntl.LOCK_EX if namespace is None else fcntl.LOCK_SH)]
            if namespace is not None:
                locks.append((f"{d}{namespace.replace('/', '_')}.lock", fcntl.LOCK_EX))
            fds = []
            for name, mode in locks:
                fd = os.open(self._dir / name, os.O_RDWR | os.O_CREAT, 0o666)
                fds.append(fd)
                try:
                    fcntl.flock(fd, mode | fcntl.LOCK_NB)
                except BlockingIOError:
                    for f in fds:
                        os.close(f)
                    fds = None
                    break
            if fds is not None:
                self._fds, self.domain_id = fds, d
                return
        what = (f"ROS_DOMAIN_ID {domain_id}" if domain_id is not None else "every ROS domain id 1..101") + \
            (f" with namespace {namespace}" if namespace else "")
        raise LaunchError(f"{what}: held by other graphs on this machine ({self._dir})")

    @staticmethod
    def _order():
        # start at a PID-dependent place so that concurrent leases rarely contend for one file
        start = os.getpid() % len(DOMAIN_IDS)
        ids = list(DOMAIN_IDS)
        return ids[start:] + ids[:start]

    def release(self):
        for fd in self._fds:
            os.close(fd)
        self._fds = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def graph_env(domain_id: int, base: dict | None = None) -> dict:
    """The environment of a graph's processes: private domain, discovery on this machine only."""
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    return env


@dataclass
class NodeResult:
    name: str
    pid: int
    returncode: int | None
    exited_by_itself: bool
    forced: str | None = None  # "SIGTERM" or "SIGKILL" when SIGINT was not enough
    peak_rss_kb: int | None = None  # VmHWM of the node's process when the graph was stopped (None: gone by then)
    cpu_s: float | None = None  # user + system CPU time of the node's process by then [s]

    @property
    def failed(self) -> bool:
        if self.forced or self.returncode is None:  # did not stop on SIGINT within the grace period
            return True
        if self.exited_by_itself:
            return self.returncode != 0
        return self.returncode not in _CLEAN_STOP_CODES


@dataclass
class _Proc:
    spec: NodeSpec
    popen: subprocess.Popen
    log_path: Path
    lines: list = field(default_factory=list)
    reader: threading.Thread | None = None
    exited_by_itself: bool = False
    forced: str | None = None
    peak_rss_kb: int | None = None
    cpu_s: float | None = None


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU time (s) of a live process, None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rpartition(")")[2].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def peak_rss_kb(pid: int) -> int | None:
    """Peak resident set size (VmHWM, kB) of a live process, None if it is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return None


class Graph:
    """A set of node processes started together and stopped together."""

    def __init__(self, specs: list[NodeSpec], env: dict, log_dir: Path, echo=None, grace: float = 5.0):
        names = [s.name for s in specs]
        self.specs = [NodeSpec(self._unique(s.name, names[:i]), s.argv) for i, s in enumerate(specs)]
        self.env, self.log_dir, self.echo, self.grace = env, Path(log_dir), echo, grace
        self.procs: list[_Proc] = []
        self._lock = threading.Lock()
        self._stopping = False

    @staticmethod
    def _unique(name, before):
        n = before.count(name)
        return name if n == 0 else f"{name}.{n}"

    # -- start ------------------------------------------------------------------------------------
    def start(self):
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for spec in self.specs:
            log_path = self.log_dir / f"{spec.name}.log"
            try:
                popen = subprocess.Popen(
                    spec.argv, env={**self.env, LAUNCHER_PID_ENV: str(os.getpid())}, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT, start_new_session=True)
            except OSError as e:
                self.stop()
                raise LaunchError(f"cannot start node {spec.name!r} ({shlex.join(spec.argv)}): {e}") from e
            proc = _Proc(spec, popen, log_path)
            proc.reader = threading.Thread(target=self._pump, args=(proc,), daemon=True)
            proc.reader.start()
            self.procs.append(proc)
        return self

    def _pump(self, proc: _Proc):
        with open(proc.log_path, "w", encoding="utf-8", errors="replace") as log:
            for raw in proc.popen.stdout:
                line = raw.decode("utf-8", errors="replace").rstrip("\n")
                proc.lines.append(line)
                log.write(line + "\n")
                log.flush()
                if self.echo is not None:
                    with self._lock:
                        self.echo.write(f"[{proc.spec.name}] {line}\n")
                        self.echo.flush()

    # -- run --------------------------------------------------------------------------------------
    def running(self) -> list[_Proc]:
        return [p for p in self.procs if p.popen.poll() is None]

    def wait(self, timeout: float | None = None, poll: float = 0.05, ignore=()) -> bool:
        """Block until a node not named in ``ignore`` exits (True) or the timeout passes (False)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            exited = [p for p in self.procs if p.popen.poll() is not None and p.spec.name not in ignore]
            if exited:
                for p in exited:
                    p.exited_by_itself = p.exited_by_itself or not self._stopping
                return True
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(poll)

    def exited(self, ignore=()) -> list[tuple[str, int]]:
        """(name, exit code) of every node that has exited, those named in ``ignore`` left out."""
        return [(p.spec.name, p.popen.poll()) for p in self.procs
                if p.popen.poll() is not None and p.spec.name not in ignore]

    def output(self, name: str) -> str:
        return "\n".join(next(p for p in self.procs if p.spec.name == name).lines)

    # -- stop -------------------------------------------------------------------------------------
    def stop(self, first=()) -> list[NodeResult]:
        """Stop the nodes one at a time, then force what is left; return each node's result.

        SIGINT goes to one process group, and the next only once that one has exited (or after
        the grace period): first the names in ``first``, in that order (e.g. the head of a chain,
        so that nothing is in flight when a recorder is stopped), then the others in the reverse
        of their start order. Whatever is still running then gets SIGTERM, and SIGKILL after a
        further grace period.

        Why one at a time: a Fast DDS 2.14 participant that deletes its readers and writers while
        it processes a peer's endpoints or participant going away can deadlock (the main thread
        waits for the PDP mutex while a discovery thread holding it waits for the reader's
        mutex; cf. eProsima/Fast-DDS#6193, #6502). With every node stopped at once about one
        node stop in 2000 hung (the paper campaign with DirectExecutor; once in a test with
        rclpy's executor); stopped one by one, no peer changes while a node tears down. Cost: the
        sum of the nodes' stop times (a run's five nodes: 1.2 s, against 0.8 s all at once)."""
        for p in self.procs:  # whoever has exited by now did so on its own
            if p.popen.poll() is not None and not self._stopping:
                p.exited_by_itself = True
        self._stopping = True
        for p in self.procs:
            if p.popen.poll() is None:
                p.peak_rss_kb = peak_rss_kb(p.popen.pid)
                p.cpu_s = cpu_seconds(p.popen.pid)
        named = [p for name in first for p in self.procs if p.spec.name == name]
        for p in named + [p for p in reversed(self.procs) if p not in named]:
            if p.popen.poll() is None:
                self._signal_group(p, signal.SIGINT)
                try:
                    p.popen.wait(timeout=self.grace)
                except subprocess.TimeoutExpired:
                    pass  # forced below with the others
        for sig, name in ((signal.SIGTERM, "SIGTERM"), (signal.SIGKILL, "SIGKILL")):
            alive = self.running()
            if not alive:
                break
            for p in alive:
                self._signal_group(p, sig)
                p.forced = name
            deadline = time.monotonic() + self.grace
            while self.running() and time.monotonic() < deadline:
                time.sleep(0.02)
        for p in self.procs:  # the leader is gone; make sure nothing it started is left behind
            self._signal_group(p, signal.SIGKILL)
            if p.reader is not None:
                p.reader.join(timeout=2.0)
        return self.results()

    @staticmethod
    def _signal_group(p: _Proc, sig):
        try:
            os.killpg(p.popen.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    def results(self) -> list[NodeResult]:
        return [NodeResult(p.spec.name, p.popen.pid, p.popen.poll(), p.exited_by_itself, p.forced, p.peak_rss_kb,
                           p.cpu_s)
                for p in self.procs]


def describe(results: list[NodeResult]) -> str:
    rows = []
    for r in results:
        how = "exited" if r.exited_by_itself else "stopped"
        extra = f" after {r.forced}" if r.forced else ""
        rows.append(f"  {r.name:<24} {how} with code {r.returncode}{extra}{'  FAILED' if r.failed else ''}")
    return "\n".join(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="run_graph.sh",
        description="Start each node as its own process on a private ROS 2 domain; when one exits, "
                    "or on Ctrl-C, stop them all. Exit 0 when every node ended cleanly, 1 when a node "
                    "failed, 130 when interrupted, 2 on a bad node spec.")
    ap.add_argument("nodes", nargs="+", metavar="NODE",
                    help="'PKG EXE [ARGS...]' (ros2 run PKG EXE) or 'cmd[(LABEL)]: PROGRAM [ARGS...]', one quoted word per node")
    ap.add_argument("--domain", type=int, default=None,
                    help="ROS_DOMAIN_ID to use (default: a free one in 1..101, leased for the run)")
    ap.add_argument("--log-dir", type=Path, default=None,
                    help="where each node's output goes (default: log/graph/<time>-<pid>)")
    ap.add_argument("--timeout", type=float, default=None, help="stop the graph after this many seconds")
    ap.add_argument("--grace", type=float, default=5.0, help="seconds between SIGINT, SIGTERM and SIGKILL")
    ap.add_argument("--quiet", action="store_true", help="do not echo the nodes' output, only write the logs")
    args = ap.parse_args(argv)

    if args.domain is not None and args.domain not in DOMAIN_IDS and args.domain != 0:
        print(f"run_graph: --domain {args.domain} is outside 0..101", file=sys.stderr)
        return 2
    try:
        specs = [parse_node(n) for n in args.nodes]
        lease = DomainLease(args.domain)
    except LaunchError as e:
        print(f"run_graph: {e}", file=sys.stderr)
        return 2
    log_dir = args.log_dir or Path("log") / "graph" / f"{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    graph = Graph(specs, graph_env(lease.domain_id), log_dir, echo=None if args.quiet else sys.stdout, grace=args.grace)

    interrupted = threading.Event()

    def on_signal(signum, _frame):
        interrupted.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    print(f"run_graph: {len(specs)} node(s) on ROS_DOMAIN_ID={lease.domain_id}, logs in {log_dir}", flush=True)
    try:
        graph.start()
        deadline = None if args.timeout is None else time.monotonic() + args.timeout
        while not interrupted.is_set():
            if graph.wait(timeout=0.1):
                break
            if deadline is not None and time.monotonic() >= deadline:
                print(f"run_graph: --timeout {args.timeout} s reached", flush=True)
                break
    except LaunchError as e:
        print(f"run_graph: {e}", file=sys.stderr)
        return 2
    finally:
        results = graph.stop()
        lease.release()
    failed = [r for r in results if r.failed]
    print("run_graph: stopped\n" + describe(results), flush=True)
    if failed:
        print(f"run_graph: {len(failed)} node(s) failed: {', '.join(r.name for r in failed)}", file=sys.stderr)
        return 1
    return 130 if interrupted.is_set() else 0


if __name__ == "__main__":
    sys.exit(main())
