"""Test configuration shared by unit and integration tests.

Unit tests import the ROS-free cores straight from ``src/<pkg>`` so that they run in a
plain Python with numpy/scipy/scikit-fuzzy, without a ROS install or a colcon build.
"""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for pkg_dir in sorted((ROOT / "src").iterdir()):
    if (pkg_dir / pkg_dir.name / "__init__.py").exists():
        path = str(pkg_dir)
        if path not in sys.path:
            sys.path.insert(0, path)


def _drop_stale_numba_caches():
    """The unit tests compile the cores from ``src/`` into numba caches beside them
    (``src/**/__pycache__``). numba checks only the file a cached function is defined in, not the
    modules it calls into, so after any source change every cache may be stale (a kernel of
    pipeline.py inlined into the IESP's): drop them all when a source file changed since the last
    test session (as scripts/setup.sh does for install/ after a build)."""
    import hashlib
    files = sorted((ROOT / "src").rglob("*.py"))
    h = hashlib.sha256()
    for f in files:
        h.update(str(f.relative_to(ROOT)).encode() + b"\0" + f.read_bytes())
    stamp = ROOT / "build" / ".iesp-src-numba-cache"
    if stamp.exists() and stamp.read_text() == h.hexdigest():
        return
    for f in (ROOT / "src").rglob("__pycache__/*.nb[ic]"):
        f.unlink(missing_ok=True)
    stamp.parent.mkdir(exist_ok=True)
    stamp.write_text(h.hexdigest())


_drop_stale_numba_caches()

import faulthandler  # noqa: E402

import pytest  # noqa: E402

import fuzz_support  # noqa: E402

fuzz_support.register_profiles()

#: after pytest-timeout's limit, how long the native-code watchdog waits before ending the run
WATCHDOG_GRACE_S = 120.0


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Arm faulthandler's C watchdog over each test: pytest-timeout's SIGALRM cannot interrupt a
    test blocked inside native code (a DDS call that never returns); the watchdog needs no GIL,
    prints every thread's stack and exits, so such a hang costs minutes of CI, not its budget."""
    marker = item.get_closest_marker("timeout")
    limit = float(marker.args[0]) if marker and marker.args else float(item.config.getini("timeout") or 0)
    if limit > 0:
        faulthandler.dump_traceback_later(limit + WATCHDOG_GRACE_S, exit=True)
    try:
        yield
    finally:
        if limit > 0:
            faulthandler.cancel_dump_traceback_later()


def pytest_terminal_summary(terminalreporter):
    """The number of generated cases each Hypothesis fuzz test ran (tests/fuzz_support.py), and the total."""
    cases = fuzz_support.CASES
    if cases:
        terminalreporter.write_sep("-", f"hypothesis cases (profile {fuzz_support.PROFILE})")
        for name, n in sorted(cases.items()):
            terminalreporter.write_line(f"{n:8d}  {name}")
        terminalreporter.write_line(f"{sum(cases.values()):8d}  total")
