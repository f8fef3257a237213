"""Where a package's YAML files are: its source tree's config/ when run from src/, else the
installed share/<package>/config (ament index)."""
import importlib
from pathlib import Path


def config_file(package: str, name: str) -> Path:
    """Path of ``config/<name>`` of ``package`` (the file need not exist)."""
    source = Path(importlib.import_module(package).__file__).resolve().parents[1] / "config" / name
    if source.parent.is_dir():
        return source
    from ament_index_python.packages import get_package_share_directory  # installed: ROS is there
    return Path(get_package_share_directory(package)) / "config" / name
