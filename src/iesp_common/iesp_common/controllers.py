"""The stability-controller plug-in interface: what a controller is, and how one is found by name.

A controller is an object with

* ``step(sensors, driver, dt) -> (EspCommand, EspDiagnostics)``: one control period, the
  dataclasses of :mod:`iesp_common.signals` (SI units, wheel order FL, FR, RL, RR, ISO 8855 /
  REP-103 axes); it should never raise (an invalid input is a flag of the diagnostics);
* ``reset()``: back to the state before the first period;
* optionally, ``supports_truth = True`` and ``step(sensors, driver, dt, truth=None)``: in the
  in-process diagnostic mode ``truth`` (:class:`iesp_common.signals.Truth`: the true slip angle,
  speed and burst wheel) replaces the controller's estimates (:func:`supports_truth`).

It is registered under a name in the Python entry-point group ``iesp.controllers``; the entry
point is a factory ``factory(cfg: dict | None) -> Controller``, where ``cfg`` is the controller's
calibration (None: the controller's own defaults). A factory may name its default calibration
files in ``default_config_files`` (a tuple of YAML paths, merged block by block in order): the
controller node then merges a user's ``config_file`` over them (see :func:`calibration`).

Adding a controller is one module and one entry point in its package's ``setup.py`` (or
``pyproject.toml``)::

    entry_points={"iesp.controllers": ["bangbang = my_esc.bangbang:BangBang"]}

Every runner finds it by that name: the graph's controller node (``ros2 run iesp_controller
controller --ros-args -p controller:=bangbang``), the in-process mode, campaigns and the scenario
file's ``controller:`` field. The shipped ``iesp``, ``linear`` and ``none`` register the same way
(``iesp_controller/setup.py``). A controller in another language plugs into the graph through the
topic contract instead (``controller: <package>/<executable>`` in a scenario file).
"""
from __future__ import annotations

import os
import re
import sys
from importlib.metadata import EntryPoint, entry_points
from typing import Protocol, runtime_checkable

from .signals import DriverInput, EspCommand, EspDiagnostics, Sensors

ENTRY_POINT_GROUP = "iesp.controllers"
#: a registered name is also the controller's label in file names, logs and campaign tables
NAME_RE = re.compile(r"^[a-z][a-z0-9_]{0,63}$")


@runtime_checkable
class Controller(Protocol):
    def step(self, sensors: Sensors, driver: DriverInput, dt: float) -> tuple[EspCommand, EspDiagnostics]: ...

    def reset(self) -> None: ...


class ControllerError(ValueError):
    """An unknown, badly registered or failing controller plug-in (the message says which)."""


def _path_stamp():
    """What the installed packages' metadata depends on: the import path and each entry's mtime
    (installing or removing a package adds or removes a ``*.dist-info`` directory in one)."""
    stamp = []
    for p in sys.path:
        try:
            stamp.append((p, os.stat(p or ".").st_mtime_ns))
        except OSError:
            stamp.append((p, None))
    return tuple(stamp)


_registry: list = [None, None]   # (path stamp, registered()'s entries) of the last scan


def registered() -> dict[str, EntryPoint]:
    """Every installed controller, by name (read from the installed packages' metadata, again
    whenever the import path or one of its directories changed, so a package installed while a
    program runs is seen; the scan of every package's metadata takes tens of ms)."""
    stamp = _path_stamp()
    if _registry[0] != stamp:
        _registry[:] = [stamp, _scan()]
    return dict(_registry[1])


def _scan() -> dict[str, EntryPoint]:
    """The entry points of group ENTRY_POINT_GROUP by name (a name registered twice: ControllerError)."""
    eps = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in eps and eps[ep.name].value != ep.value:
            raise ControllerError(f"controller name {ep.name!r} is registered twice in '{ENTRY_POINT_GROUP}': "
                                  f"{eps[ep.name].value} and {ep.value}")
        eps[ep.name] = ep
    return eps


def names() -> tuple[str, ...]:
    return tuple(sorted(registered()))


def name_problem(name) -> str | None:
    """Why ``name`` is not a registered controller's name (None: it is one)."""
    if isinstance(name, str) and name in names():
        return None
    return f"must be a registered controller ({', '.join(names()) or 'none installed'}; entry-point group {ENTRY_POINT_GROUP})"


def factory(name: str):
    """The factory registered as ``name``; a ControllerError naming what is installed otherwise."""
    eps = registered()
    if name not in eps:
        have = ", ".join(sorted(eps)) or "none (is iesp_controller built and on the path?)"
        raise ControllerError(f"no controller {name!r} is registered in '{ENTRY_POINT_GROUP}'; installed: {have}")
    if not NAME_RE.match(name):
        raise ControllerError(f"controller {name!r} ({eps[name].value}): a registered name must match "
                              f"{NAME_RE.pattern} (it names files, nodes' logs and table columns)")
    try:
        return eps[name].load()
    except Exception as e:   # noqa: BLE001 - a broken plug-in must say which one
        raise ControllerError(f"controller {name!r}: cannot load {eps[name].value}: {type(e).__name__}: {e}") from None


def default_files(name: str) -> tuple:
    """The YAML files the controller ``name`` merges, in order, for its default calibration."""
    return tuple(getattr(factory(name), "default_config_files", ()))


def calibration(name: str, config: dict | None = None) -> dict | None:
    """The calibration the controller ``name`` is built with: its default files merged in order,
    then ``config``'s top-level blocks over them (a block given replaces the default block).
    None when the controller names no defaults and ``config`` is None (it uses its own)."""
    from .config import merge_yaml
    files = default_files(name)
    if not files and config is None:
        return None
    merged = merge_yaml(files)
    merged.update(config or {})
    return merged


def supports_truth(ctl) -> bool:
    """Whether the controller ``ctl`` (an instance or its factory) takes the true states in its
    step, ``step(sensors, driver, dt, truth=signals.Truth(...))``, for the in-process diagnostic
    mode (estimation vs control): it says so with a class attribute ``supports_truth = True``
    (the pipeline's ``StabilityController`` does). A plug-in without it runs as before, and a run
    in truth mode refuses it."""
    return getattr(ctl, "supports_truth", False) is True


def make_controller(name: str, cfg: dict | None = None) -> Controller:
    """A new controller ``name`` with calibration ``cfg`` (None: its defaults)."""
    make = factory(name)
    try:
        ctl = make(cfg)
    except ControllerError:
        raise
    except (KeyError, TypeError, ValueError) as e:
        raise ControllerError(f"controller {name!r}: invalid calibration: {type(e).__name__}: {e}") from None
    if not isinstance(ctl, Controller):
        raise ControllerError(f"controller {name!r}: {type(ctl).__name__} has no step(sensors, driver, dt) and reset()")
    return ctl
