"""A controller from a package of its own, which touches no file of this project: made and
installed by the test, it runs by its registered name in-process and through the node graph,
with the same summary to the last bit (the one seam every runner uses: iesp_common.controllers)."""
import json
import math
import os
import subprocess
import sys
import textwrap

import pytest

from conftest import HERE

ROOT = HERE.parents[1]
HEADLINE = ROOT / "scenarios" / "paper_bend100_rr_burst_iesp.yaml"

BANGBANG = '''
"""A bang-bang yaw-moment controller: +-1500 N m against the yaw-rate error beyond 0.05 rad/s."""
from iesp_controller.pipeline import StabilityController


class BangBang(StabilityController):
    def _control(self, e_beta, e_psi_dot, limit, dt, flags):
        if abs(e_psi_dot) < 0.05:
            return 0.0, 0.0
        return (-1500.0 if e_psi_dot > 0.0 else 1500.0), 0.0
'''

SETUP = '''
from setuptools import setup
setup(name="bangbang-esc", version="0.1", packages=["bangbang_esc"],
      entry_points={"iesp.controllers": ["bangbang = bangbang_esc.bangbang:BangBang"]})
'''


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory):
    """The package built and installed (pip, into a directory of its own, found via PYTHONPATH
    as any installed package is): an environment in which 'bangbang' is a registered controller."""
    d = tmp_path_factory.mktemp("plugin")
    src = d / "src"
    (src / "bangbang_esc").mkdir(parents=True)
    (src / "bangbang_esc" / "__init__.py").write_text("")
    (src / "bangbang_esc" / "bangbang.py").write_text(textwrap.dedent(BANGBANG))
    (src / "setup.py").write_text(textwrap.dedent(SETUP))
    site = d / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                        "--disable-pip-version-check", "--no-index", "--target", str(site), str(src)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}


def inprocess(env, controller):
    r = subprocess.run([sys.executable, "-m", "iesp_tools.inprocess", str(HEADLINE), "--controller", controller,
                        "--json"], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    d = json.loads(r.stdout)
    assert d["controller"] == controller
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()
            if k not in ("scenario", "controller", "truth", "wall_time")}   # the run's labels, not its summary


def test_a_plugin_controller_runs_in_process_and_through_the_graph_alike(plugin_env, tmp_path):
    r = subprocess.run([sys.executable, "-c", "from iesp_common import controllers; print(controllers.names())"],
                       capture_output=True, text=True, env=plugin_env, timeout=60)
    assert r.returncode == 0 and "'bangbang'" in r.stdout, r.stdout + r.stderr
    mine = inprocess(plugin_env, "bangbang")
    # it is really this controller: not the IESP's result, not the uncontrolled car's
    assert mine != inprocess(plugin_env, "iesp") and mine != inprocess(plugin_env, "none")
    g = subprocess.run([str(ROOT / "scripts" / "run_scenario.sh"), str(HEADLINE), "--controller", "bangbang",
                        "--out", str(tmp_path / "runs"), "--quiet"], capture_output=True, text=True, env=plugin_env,
                       timeout=600)
    assert g.returncode == 0, g.stdout[-3000:] + g.stderr[-3000:]
    [run_dir] = (tmp_path / "runs").iterdir()
    graph = json.loads((run_dir / "summary.json").read_text())
    assert graph["controller"] == "bangbang"     # the label is the controller that ran, not the file's
    assert f"{graph['scenario']} (bangbang): " in g.stdout, g.stdout[-2000:]
    flags = mine.pop("flags")     # summary.json keeps them beside the summary
    assert graph["summary"] == mine, (graph["summary"], mine)
    assert graph["flags"] == flags, (graph["flags"], flags)
    log = (run_dir / "logs" / "controller.log").read_text()
    assert "bangbang controller" in log, log[-2000:]


def test_an_unknown_controller_is_refused_naming_the_installed_ones(plugin_env, tmp_path):
    r = subprocess.run([sys.executable, "-m", "iesp_tools.inprocess", str(HEADLINE), "--controller", "nosuch"],
                       capture_output=True, text=True, env=plugin_env, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "no controller 'nosuch' is registered in 'iesp.controllers'; installed: bangbang, iesp, linear, none" \
        in r.stderr, r.stderr
    g = subprocess.run([str(ROOT / "scripts" / "run_scenario.sh"), str(HEADLINE), "--controller", "nosuch",
                        "--out", str(tmp_path / "runs")], capture_output=True, text=True, env=plugin_env, timeout=120)
    assert g.returncode == 2 and "--controller 'nosuch': must be a registered controller (bangbang, iesp, linear, none" \
        in g.stderr, g.stderr
    assert not (tmp_path / "runs").exists()   # refused before anything started
