"""scripts/env.sh gives a shell `ros2 run` / `ros2 pkg executables` over the installed executables."""
import shutil
import subprocess

import pytest

from conftest import HERE

ROOT = HERE.parents[1]


def bash(script):
    return subprocess.run(["bash", "-c", f"source {ROOT}/scripts/env.sh && {script}"],
                          capture_output=True, text=True, timeout=120)


pytestmark = pytest.mark.skipif(shutil.which("ros2") is not None,
                                reason="a real ros2 command exists: env.sh does not define its own")


def test_pkg_executables_lists_the_installed_nodes():
    r = bash("ros2 pkg executables iesp_vehicle_sim")
    assert r.returncode == 0, r.stderr
    assert "iesp_vehicle_sim plant" in r.stdout.splitlines()


def test_ros2_run_runs_the_installed_executable_with_its_arguments():
    r = bash("ros2 run iesp_vehicle_sim plant --ros-args -p road_mu:=-1.0")
    assert r.returncode == 2
    assert "parameter 'road_mu' = -1.0" in r.stderr


def test_ros2_run_names_what_is_missing():
    r = bash("ros2 run no_such_pkg plant")
    assert r.returncode == 1 and "package 'no_such_pkg' not found" in r.stderr
    r = bash("ros2 run iesp_vehicle_sim no_such_exe")
    assert r.returncode == 1 and "no executable 'no_such_exe' in package 'iesp_vehicle_sim'" in r.stderr
    r = bash("ros2 topic list")
    assert r.returncode == 2 and "only 'ros2 run' and 'ros2 pkg executables'" in r.stderr
