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


def read_yaml(path, error=ValueError) -> dict:
    """The mapping in a YAML file; ``error`` (a ValueError subclass) naming the file if it cannot be
    read, is not YAML, or is not a mapping at the top.

    Parsed by libyaml where PyYAML has it (``CSafeLoader``: the same safe types, about 8 times
    faster than the pure-Python parser; an in-process run reads five of these files, and the pure
    parser took about 3 % of its time)."""
    import yaml
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise error(f"{path}: cannot read: {e.strerror or e}") from None
    try:
        data = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except yaml.YAMLError as e:
        raise error(f"{path}: not valid YAML: {e}") from None
    if not isinstance(data, dict):
        raise error(f"{path}: the top level must be a mapping, not {type(data).__name__}")
    return data
