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
