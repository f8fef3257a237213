"""The run's flags, defined once: what counts as a flag, how a run's flags are collected, listed,
and turned into the run's exit code. ROS-free: the scenario node (graph mode, from the messages)
and the in-process mode (from the cores' outputs) feed the same :class:`FlagCollector`, so both
modes list the same flags for the same run.

A flag is one (source, name) pair: ``source`` the node that raised it (``plant``, ``driver``,
``controller``, ``abs``, or ``run`` for what the harness sees), ``name`` what it says, ``kind``
one of :data:`KINDS`. Each is listed once with the number of control periods (or messages, for a
counter) it was raised in and the simulated time it was first raised at.

What is a flag and what is not: an ECU's diagnostics also name what it did on purpose in normal
driving (``low_speed``, ``*_saturated`` of a fuzzy output, ``tyre_fault_{i}`` of the burst
detection, ``wheel_{i}_rejected``, ``brake_{i}_capped``, ...): those are its operating state, not
flags. The flags are the names of :data:`INVALID_INPUT` (an input that was NaN or out of range and
was substituted), the dropped duplicate / late messages of each node's lockstep join, the plant's
refused commands and fail-safe periods, the wire's faults as a receiver sees them (``WIRE_FLAGS``:
a message missing from a topic's sequence of samples, a duplicate or late one, a malformed one),
the lost nodes (``node_lost:<node>``: a node going on without another's input, issue 21 item 3;
``node_exited:<node>``: the harness saw the process end before the run) and the security alarms
(``foreign_publisher:<topic>``: a receiver refused the messages of a publisher that is not the
topic's, ``iesp_common.guard``; any source).
"""
from __future__ import annotations

import math
import re

#: the kinds of flag, in the order a listing names them
INPUT_INVALID, DROPPED, FAILSAFE, SECURITY_ALARM, LOST_NODE = (
    "input_invalid", "dropped", "failsafe", "security_alarm", "lost_node")
KINDS = (INPUT_INVALID, DROPPED, FAILSAFE, SECURITY_ALARM, LOST_NODE)
KIND_TEXT = {INPUT_INVALID: "input invalid", DROPPED: "messages dropped", FAILSAFE: "fail-safe",
             SECURITY_ALARM: "SECURITY ALARM", LOST_NODE: "NODE LOST"}
#: the sources, in the order a listing names flags raised at the same time
SOURCES = ("run", "plant", "driver", "controller", "abs", "scenario")

#: an ECU's diagnostics flag names that are flags (invalid inputs; ``{}`` = a wheel index or any
#: number); every other name of its diagnostics is its operating state
#: the driver's and the scenario node's flag: a ground truth with a non-finite value they read
GROUND_TRUTH_INVALID = "ground_truth_invalid"
INVALID_INPUT = {
    "driver": (GROUND_TRUTH_INVALID,),
    "controller": ("dt_nan", "dt_nonpositive", "yaw_rate_nan", "ay_nan", "ax_nan", "road_wheel_angle_meas_nan",
                   "road_wheel_angle_cmd_nan", "wheel_speeds_invalid", "brake_pedal_nan", "command_zeroed"),
    "abs": ("dt_nan", "dt_nonpositive", "brake_pedal_nan", "brake_pedal_saturated", "throttle_nan",
            "throttle_saturated", "engine_torque_cut_nan", "engine_torque_cut_saturated", "brake_delta_{}_nan",
            "brake_delta_invalid", "ax_nan", "ay_nan", "yaw_rate_nan", "road_wheel_angle_nan",
            "wheel_speeds_invalid", "true_slip_missing"),
}
_PATTERNS = {src: re.compile("|".join(re.escape(n).replace(r"\{\}", r"\d+") for n in names) + r"\Z")
             for src, names in INVALID_INPUT.items()}

#: the names of the counters and fail-safe states the nodes report (one place for both modes)
DROPPED_MESSAGES = "duplicate_or_late_dropped"     # a lockstep join's / the plant's gate's dropped count
COMMAND_REFUSED = "command_refused"                # the plant: a command with non-finite values
FAILSAFE_NAMES = {1: "failsafe_hold", 2: "failsafe_release"}   # = iesp_msgs/PlantStatus FAILSAFE_*
#: a receiver's flags of what it saw on one wire, ``<name>:<topic>`` (any source; kind DROPPED):
#: samples missing from the topic's sequence (a message lost or undeliverable: dropped on the way,
#: malformed and discarded by the DDS layer, or never sent), a second copy of a sample, a sample
#: older than one already received, a message that could not be deserialized
MISSING, DUPLICATE, LATE, MALFORMED = "message_missing", "dropped_duplicate", "dropped_late", "dropped_malformed"
WIRE_FLAGS = (MISSING, DUPLICATE, LATE, MALFORMED)
_WIRE = re.compile("(" + "|".join(WIRE_FLAGS) + r"):/\S+\Z")


def wire_flag(name: str, topic: str) -> str:
    """The flag ``name`` (one of :data:`WIRE_FLAGS`) of ``topic``: "message_missing:/vehicle/imu"."""
    if name not in WIRE_FLAGS:
        raise ValueError(f"unknown wire flag {name!r}; expected one of {WIRE_FLAGS}")
    return f"{name}:{topic}"
#: a security alarm: a receiver refused messages of a foreign publisher of the topic (iesp_common.guard)
FOREIGN_PUBLISHER = "foreign_publisher"


def foreign_publisher(topic: str) -> str:
    """The security alarm's flag name for ``topic`` ("foreign_publisher:/esp/command")."""
    return f"{FOREIGN_PUBLISHER}:{topic}"

#: the exit codes of a run (``run_scenario.sh``, ``python -m iesp_tools.inprocess``); 0-3 and 130
#: are the graph's own (README, "Exit codes"), 4 and 5 come from the run's flags
EXIT_OK = 0                 # the run completed (whatever its input / drop / fail-safe flags)
EXIT_FAILED = 1             # the run did not complete (a node failed, no summary, timed out)
EXIT_INVALID = 2            # an invalid scenario, parameter or node name: nothing ran
EXIT_STARTUP_TIMEOUT = 3    # a node's start-up gate gave up (its output names what was missing)
EXIT_SECURITY_ALARM = 4     # the run completed with a security alarm among its flags
EXIT_LOST_NODE = 5          # the run completed with a lost (killed, frozen) node among its flags
EXIT_INTERRUPTED = 130      # Ctrl-C


#: a node's report that it goes on without another node's input (issue 21 item 3: the ABS without
#: the controller's command, the plant without the ABS's or the driver's), raised in every period
#: it does; ``{}`` = the lost node's name (``iesp_common.graph.NODES``)
NODE_LOST = "node_lost:{}"
#: the harness's record of a node process that ended before the run did (``{}``: its name)
NODE_EXITED = "node_exited:{}"


def node_lost(node: str) -> str:
    """The flag name of a lost ``node``."""
    return NODE_LOST.format(node)


def flag_kind(source: str, name: str) -> str | None:
    """The kind of ECU ``source``'s diagnostics flag ``name``, None when it is operating state."""
    if name.startswith(FOREIGN_PUBLISHER + ":"):
        return SECURITY_ALARM
    if name.startswith(NODE_LOST.format("")):
        return LOST_NODE
    if _WIRE.match(name):
        return DROPPED
    pattern = _PATTERNS.get(source)
    return INPUT_INVALID if pattern is not None and pattern.match(name) else None


class FlagCollector:
    """The flags of one run, fed period by period (in any order of sources and of periods)."""

    def __init__(self):
        self._flags: dict = {}     # (source, name) -> [kind, count, first_t]
        self._totals: dict = {}    # (source, name) -> the counter's last total

    def raise_flag(self, source: str, name: str, kind: str, t: float, n: int = 1):
        """Flag ``name`` of ``source`` raised ``n`` times at simulated time ``t`` [s]."""
        if kind not in KINDS:
            raise ValueError(f"unknown flag kind {kind!r}; expected one of {KINDS}")
        if source not in SOURCES:
            raise ValueError(f"unknown flag source {source!r}; expected one of {SOURCES}")
        if n <= 0:
            return
        entry = self._flags.get((source, name))
        if entry is None:
            self._flags[(source, name)] = [kind, n, float(t)]
        else:
            entry[1] += n
            entry[2] = min(entry[2], float(t))

    def ecu_flags(self, source: str, t: float, names):
        """An ECU's diagnostics flags of the period at ``t``: its flags counted, its operating state not."""
        for name in dict.fromkeys(names):   # a name twice in one period counts once
            kind = flag_kind(source, name)
            if kind is not None:
                self.raise_flag(source, name, kind, t)

    def counter(self, source: str, name: str, kind: str, t: float, total: int):
        """A node's running count ``total`` of ``name`` as reported at ``t``: its increase counted."""
        key = (source, name)
        previous = self._totals.get(key, 0)
        if total > previous:
            self._totals[key] = total
            self.raise_flag(source, name, kind, t, total - previous)

    def failsafe(self, t: float, state: int):
        """The plant's fail-safe state of the period that began at ``t`` (PlantStatus FAILSAFE_*)."""
        if state:
            self.raise_flag("plant", FAILSAFE_NAMES.get(state, f"failsafe_{state}"), FAILSAFE, t)

    def records(self) -> list:
        """Every flag as ``{source, name, kind, count, first_time}``, by first time, then source, then name."""
        rank = {s: i for i, s in enumerate(SOURCES)}
        rows = sorted(self._flags.items(), key=lambda kv: (kv[1][2], rank[kv[0][0]], kv[0][1]))
        return [{"source": s, "name": n, "kind": kind, "count": count, "first_time": first}
                for (s, n), (kind, count, first) in rows]


def exit_code(records) -> int:
    """The exit code of a completed run with these flag records: 4 with a security alarm, else 5
    with a lost node, else 0."""
    kinds = {r["kind"] for r in records}
    return EXIT_SECURITY_ALARM if SECURITY_ALARM in kinds else EXIT_LOST_NODE if LOST_NODE in kinds else EXIT_OK


def count(records) -> int:
    """How many times flags were raised in all (the campaign's column)."""
    return sum(r["count"] for r in records)


def format_flags(records) -> str:
    """The flags for the printed output: one line for a clean run, else a line per flag."""
    if not records:
        return "flags: none (no invalid input, dropped message, fail-safe, security alarm or lost node)"
    lines = [f"flags: {len(records)} raised, {count(records)} times in all"]
    for r in records:
        t = r["first_time"]
        first = "t = ?" if t is None or (isinstance(t, float) and math.isnan(t)) else f"t = {t:.3f} s"
        lines.append(f"  {r['source']:10s} {r['name']} ({KIND_TEXT[r['kind']]}): {r['count']} x, first at {first}")
    return "\n".join(lines)
