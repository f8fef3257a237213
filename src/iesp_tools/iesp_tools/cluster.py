"""Where the runs of a campaign, a calibration and a manoeuvre series execute: Dask distributed.

One execution path from a laptop to a cluster (issue 19). :func:`pool` gives a
``concurrent.futures.Executor`` whose tasks run on Dask workers:

* by default an embedded ``LocalCluster`` of ``workers`` worker processes (one thread each: a run
  at a time per process), started and stopped by the command itself;
* with ``--scheduler tcp://HOST:PORT`` (or the environment variable ``IESP_SCHEDULER``) the same
  tasks go to an existing cluster (``dask scheduler`` and ``dask worker`` processes started by
  hand, or by a deployment package: README, "Campaigns beyond one machine").

Each task is one run: its input (a scenario file, the mode, a controller calibration) goes in,
a summary row comes out; the client alone writes the results. Every task carries the client's
code fingerprint (``campaign.code_fingerprint``): a worker whose installed code differs refuses
it (:class:`CodeMismatch`) instead of producing mixed results, and every worker present at the
start is asked before the first run (:func:`check_workers`).

Faults: a worker process that dies in the middle of a run (SIGKILL, the OOM killer) loses that
run only; the scheduler runs it again on another worker (Dask's ``allowed-failures``, 3 by
default: a run whose worker died more often is a failed run, ``KilledWorker``). A run that fails
on its own (non-zero exit, timeout) returns a failed row and is not retried. A scheduler that
cannot be reached is a :class:`ClusterError` naming the address, before any run starts.

Graph-mode runs on a worker lease their DDS domain ids on the worker's own host
(``iesp_common.launch.DomainLease``: lock files in the host's temporary directory, so two workers
on one host never share a domain and workers on different hosts may reuse ids), and write their
run directory under the campaign directory's path *as the worker sees it*: on one host, or with
that path on storage shared by every host, the client reads it; otherwise it stays on the
worker's host (the results' ``worker`` column says which).
"""
from __future__ import annotations

import logging
import os
import signal
import socket
import sys
from concurrent.futures import Executor
from contextlib import contextmanager

#: the environment variable naming an existing scheduler (the ``--scheduler`` option wins)
SCHEDULER_ENV = "IESP_SCHEDULER"
#: s to reach an existing scheduler, and for it to have a worker, before giving up
CONNECT_TIMEOUT_S = 10.0


class ClusterError(RuntimeError):
    """The cluster cannot run the work: an unreachable scheduler, no workers, a worker refusing."""


class CodeMismatch(ClusterError):
    """A worker's installed code differs from the client's: it refuses the task."""


def scheduler_address(option: str | None = None) -> str | None:
    """The scheduler to use: the option, else ``$IESP_SCHEDULER``, else None (an embedded cluster)."""
    return option or os.environ.get(SCHEDULER_ENV) or None


def add_arguments(ap, what: str = "runs") -> None:
    """The ``--scheduler`` option of the commands that run through :func:`pool`."""
    ap.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                    help=f"send the {what} to an existing Dask scheduler (default: ${SCHEDULER_ENV}, else an "
                         f"embedded cluster of --workers worker processes)")


# ------------------------------------------------------------------------------ on a worker

_CODE: dict = {}


def worker_code(names=()) -> str:
    """This process's code fingerprint for the controllers ``names`` (computed once per set)."""
    key = tuple(sorted(set(names)))
    if key not in _CODE:
        from .campaign import code_fingerprint
        _CODE[key] = code_fingerprint(key)
    return _CODE[key]


def where() -> str:
    """The Dask worker this runs on (its address), or None outside a worker."""
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return None


def _checked(code: str, names: tuple, fn, *args):
    """A task: ``fn(*args)`` once this worker's code is the client's (else CodeMismatch)."""
    mine = worker_code(names)
    if mine != code:
        raise CodeMismatch(f"worker {where()} on {socket.gethostname()}: its installed code (code_sha "
                           f"{mine[:12]}) differs from the client's ({code[:12]}); it refuses the task. Run every "
                           f"worker from a workspace set up on the same commit (scripts/setup.sh)")
    return fn(*args)


def dask_setup(worker=None):
    """Dask's preload hook, run in each embedded worker process: Ctrl-C in the terminal reaches the
    whole process group, and the client alone decides what stops (it closes the cluster)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# ------------------------------------------------------------------------------ on the client

class Pool(Executor):
    """``submit`` / ``map`` of ``concurrent.futures`` on a Dask client; every task code-checked."""

    def __init__(self, client, code: str, names=()):
        self.client, self.code, self.names = client, code, tuple(sorted(set(names)))
        self._ex = client.get_executor(pure=False)

    def submit(self, fn, /, *args, **kwargs):
        if kwargs:
            raise TypeError("Pool.submit: positional arguments only")
        return self._ex.submit(_checked, self.code, self.names, fn, *args)

    def map(self, fn, *iterables, timeout=None, chunksize=1):
        futs = [self.submit(fn, *a) for a in zip(*iterables)]
        return (f.result(timeout) for f in futs)

    def shutdown(self, wait=True, *, cancel_futures=False):
        self._ex.shutdown(wait=wait and not cancel_futures)


def check_workers(client, code: str, names=()) -> None:
    """Every worker now in the cluster runs the client's code (ClusterError naming those that do
    not, or that cannot import this package)."""
    try:
        theirs = client.run(worker_code, tuple(sorted(set(names))))
    except ImportError as e:
        raise ClusterError(f"a worker cannot import the workspace's packages ({e}): start the workers in the "
                           f"workspace's environment (source scripts/env.sh)") from None
    bad = {a: c for a, c in theirs.items() if c != code}
    if bad:
        raise CodeMismatch(f"{len(bad)} of {len(theirs)} worker(s) run other code than this client (code_sha "
                           f"{code[:12]}): " + ", ".join(f"{a} ({c[:12]})" for a, c in sorted(bad.items()))
                           + "; run every worker from a workspace set up on the same commit (scripts/setup.sh)")


def _has_bokeh() -> bool:
    try:
        import bokeh  # noqa: F401
        return True
    except ImportError:
        return False


@contextmanager
def pool(workers: int = 1, scheduler: str | None = None, names=(), code: str | None = None, stream=None):
    """A :class:`Pool` on an embedded LocalCluster of ``workers`` processes or, with
    ``scheduler`` (or ``$IESP_SCHEDULER``), on that existing cluster; closed on leaving.
    ``names``: the controllers the tasks run (their plug-in packages are in the fingerprint);
    ``code``: the client's fingerprint (default: computed here). One line on ``stream`` (default
    stderr) says where the work goes, with the dashboard's address when the cluster has one."""
    import dask
    from distributed import Client, LocalCluster

    stream = stream or sys.stderr
    code = code or worker_code(names)
    address = scheduler_address(scheduler)
    cluster = None
    if address:
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as e:
            raise ClusterError(f"scheduler {address}: cannot be reached within {CONNECT_TIMEOUT_S:g} s "
                               f"({type(e).__name__}: {e})") from None
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except TimeoutError:
            client.close()
            raise ClusterError(f"scheduler {address}: no worker within {CONNECT_TIMEOUT_S:g} s (start some: "
                               f"dask worker {address} --nthreads 1)") from None
    else:
        # one run per worker thread, the rest queued on the scheduler (Dask's default 1.1 lets a
        # one-thread worker hold two): the last runs go to idle workers, a killed one loses one run
        with dask.config.set({"distributed.scheduler.worker-saturation": 1.0}):
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.ERROR,
                                   preload=["iesp_tools.cluster"])
        client = Client(cluster, set_as_default=False)
    try:
        check_workers(client, code, names)
        n = len(client.scheduler_info(n_workers=-1)["workers"])
        dash = client.dashboard_link if "dashboard" in client.scheduler_info()["services"] else None
        stream.write(f"dask: {n} worker(s) on {'scheduler ' + address if address else 'an embedded LocalCluster'}"
                     + (f"; dashboard {dash}" + ("" if _has_bokeh() else " (its pages need bokeh, not installed)")
                        if dash else "") + "\n")
        stream.flush()
        yield Pool(client, code, names)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
