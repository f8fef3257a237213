"""The run's flags (iesp_common.flags): the collector, the listing, the exit codes, and a real
flag raised in a closed-loop in-process run reaching its summary and printed output."""
import json
from pathlib import Path

import pytest

from iesp_common import flags
from iesp_common.flags import FlagCollector

SCEN = Path(__file__).resolve().parents[2] / "scenarios"


def test_an_empty_run_has_no_flags_and_says_so_in_one_line():
    c = FlagCollector()
    assert c.records() == []
    text = flags.format_flags(c.records())
    assert "\n" not in text and text.startswith("flags: none")
    assert flags.exit_code([]) == flags.EXIT_OK == 0


def test_counts_and_first_times_per_source_and_name():
    c = FlagCollector()
    for k in range(5, 8):
        c.ecu_flags("controller", k * 0.005, ("yaw_rate_nan", "command_zeroed", "low_speed"))
    c.ecu_flags("abs", 0.03, ("yaw_rate_nan", "brake_1_capped", "brake_delta_2_nan"))
    rec = {(r["source"], r["name"]): r for r in c.records()}
    assert set(rec) == {("controller", "yaw_rate_nan"), ("controller", "command_zeroed"),
                        ("abs", "yaw_rate_nan"), ("abs", "brake_delta_2_nan")}   # operating state left out
    assert rec["controller", "yaw_rate_nan"]["count"] == 3
    assert rec["controller", "yaw_rate_nan"]["first_time"] == 5 * 0.005
    assert rec["abs", "brake_delta_2_nan"] == {"source": "abs", "name": "brake_delta_2_nan", "kind": flags.INPUT_INVALID,
                                               "count": 1, "first_time": 0.03}


def test_a_name_twice_in_one_period_counts_once_and_a_later_report_of_an_earlier_time_moves_the_first_time():
    c = FlagCollector()
    c.ecu_flags("controller", 1.0, ("ax_nan", "ax_nan"))
    c.ecu_flags("controller", 0.5, ("ax_nan",))
    [r] = c.records()
    assert (r["count"], r["first_time"]) == (2, 0.5)


def test_counters_count_their_increase_from_the_first_time_it_rose():
    c = FlagCollector()
    for t, total in ((0.0, 0), (0.005, 0), (0.01, 2), (0.015, 2), (0.02, 3)):
        c.counter("abs", flags.DROPPED_MESSAGES, flags.DROPPED, t, total)
    [r] = c.records()
    assert (r["kind"], r["count"], r["first_time"]) == (flags.DROPPED, 3, 0.01)


def test_failsafe_periods_are_counted_by_state():
    c = FlagCollector()
    for k, state in enumerate((0, 1, 1, 2, 2, 2, 0)):
        c.failsafe(k * 0.005, state)
    rec = {r["name"]: r for r in c.records()}
    assert rec["failsafe_hold"]["count"] == 2 and rec["failsafe_hold"]["first_time"] == 0.005
    assert rec["failsafe_release"]["count"] == 3 and rec["failsafe_release"]["first_time"] == 3 * 0.005


def test_records_are_ordered_by_first_time_then_source_then_name_whatever_the_arrival_order():
    def feed(order):
        c = FlagCollector()
        for item in order:
            c.raise_flag(*item)
        return c.records()
    items = [("abs", "ax_nan", flags.INPUT_INVALID, 1.0), ("controller", "yaw_rate_nan", flags.INPUT_INVALID, 1.0),
             ("controller", "ax_nan", flags.INPUT_INVALID, 1.0), ("plant", "failsafe_hold", flags.FAILSAFE, 2.0),
             ("run", "controller", flags.LOST_NODE, 0.5)]
    a, b = feed(items), feed(items[::-1])
    assert a == b
    assert [(r["source"], r["name"]) for r in a] == [("run", "controller"), ("controller", "ax_nan"),
                                                     ("controller", "yaw_rate_nan"), ("abs", "ax_nan"),
                                                     ("plant", "failsafe_hold")]


def test_unknown_kinds_and_sources_are_refused():
    with pytest.raises(ValueError, match="kind"):
        FlagCollector().raise_flag("abs", "x", "bad_kind", 0.0)
    with pytest.raises(ValueError, match="source"):
        FlagCollector().raise_flag("nobody", "x", flags.DROPPED, 0.0)


def test_the_exit_code_of_a_run_by_its_flags():
    def rec(kind):
        return {"source": "run", "name": "x", "kind": kind, "count": 1, "first_time": 0.0}
    assert flags.exit_code([rec(flags.INPUT_INVALID), rec(flags.DROPPED), rec(flags.FAILSAFE)]) == 0
    assert flags.exit_code([rec(flags.INPUT_INVALID), rec(flags.SECURITY_ALARM)]) == flags.EXIT_SECURITY_ALARM == 4
    assert flags.exit_code([rec(flags.LOST_NODE)]) == flags.EXIT_LOST_NODE == 5
    assert flags.exit_code([rec(flags.LOST_NODE), rec(flags.SECURITY_ALARM)]) == flags.EXIT_SECURITY_ALARM
    codes = [flags.EXIT_OK, flags.EXIT_FAILED, flags.EXIT_INVALID, flags.EXIT_STARTUP_TIMEOUT,
             flags.EXIT_SECURITY_ALARM, flags.EXIT_LOST_NODE, flags.EXIT_INTERRUPTED]
    assert len(set(codes)) == len(codes)


def test_a_node_lost_report_is_a_lost_node_flag_from_any_source():
    c = FlagCollector()
    c.ecu_flags("abs", 2.0, [flags.node_lost("controller"), "brake_0_capped"])   # a cap is operating state
    c.ecu_flags("abs", 2.005, [flags.node_lost("controller")])
    assert flags.flag_kind("plant", flags.node_lost("abs")) == flags.LOST_NODE
    assert c.records() == [{"source": "abs", "name": "node_lost:controller", "kind": flags.LOST_NODE, "count": 2,
                            "first_time": 2.0}]
    assert flags.exit_code(c.records()) == flags.EXIT_LOST_NODE
    assert "node_lost:controller (NODE LOST): 2 x, first at t = 2.000 s" in flags.format_flags(c.records())


def test_the_listing_names_each_flag_with_its_count_and_first_time():
    c = FlagCollector()
    c.raise_flag("controller", "yaw_rate_nan", flags.INPUT_INVALID, 2.0, 10)
    c.raise_flag("abs", "esp_command_foreign", flags.SECURITY_ALARM, 3.5)
    lines = flags.format_flags(c.records()).splitlines()
    assert lines[0] == "flags: 2 raised, 11 times in all"
    assert "controller" in lines[1] and "yaw_rate_nan (input invalid): 10 x, first at t = 2.000 s" in lines[1]
    assert "SECURITY ALARM" in lines[2] and "t = 3.500 s" in lines[2]


# -- closed loop, in-process: a NaN yaw rate for ten samples, through the ECUs' sensor inputs
NAN_FROM, NAN_N = 400, 10


@pytest.fixture
def nan_yaw_rate(monkeypatch):
    """The in-process run's sensors with a NaN yaw rate at samples NAN_FROM .. NAN_FROM + NAN_N - 1."""
    from iesp_tools import inprocess
    from nan_sensor import nan_yaw_rate_model
    monkeypatch.setattr(inprocess, "SensorModel", nan_yaw_rate_model(inprocess.SensorModel, NAN_FROM, NAN_N))


def test_a_nan_yaw_rate_reaches_the_in_process_summary_with_its_count_and_first_time(nan_yaw_rate):
    from iesp_scenario.scenario import load_scenario
    from iesp_tools.inprocess import run_scenario
    sc = load_scenario(SCEN / "bend100_no_burst.yaml")
    res = run_scenario(sc, record=False)
    rec = {(r["source"], r["name"]): r for r in res.flags}
    t0 = NAN_FROM * sc.control_period
    for key in (("controller", "yaw_rate_nan"), ("controller", "command_zeroed"), ("abs", "yaw_rate_nan")):
        assert rec[key]["count"] == NAN_N, (key, res.flags)
        assert rec[key]["first_time"] == t0
        assert rec[key]["kind"] == flags.INPUT_INVALID
    assert flags.exit_code(res.flags) == 0   # input flags: the run completed, exit 0


def test_the_in_process_cli_prints_the_flags_and_puts_them_in_its_json(nan_yaw_rate, capsys):
    from iesp_tools import inprocess
    assert inprocess.main([str(SCEN / "bend100_no_burst.yaml"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out.replace("NaN", "null"))
    assert {(r["source"], r["name"], r["count"]) for r in d["flags"]} >= {("controller", "yaw_rate_nan", NAN_N)}
    assert inprocess.main([str(SCEN / "bend100_no_burst.yaml")]) == 0
    out = capsys.readouterr().out
    assert "flags: 3 raised" in out and "yaw_rate_nan (input invalid): 10 x, first at t = 2.000 s" in out


def test_a_clean_in_process_run_says_so_in_one_line(capsys):
    from iesp_tools import inprocess
    assert inprocess.main([str(SCEN / "straight_side_wind_gust.yaml")]) == 0
    assert sum(line.startswith("flags: none") for line in capsys.readouterr().out.splitlines()) == 1


def test_a_run_with_a_security_alarm_or_a_lost_node_exits_with_its_own_code(monkeypatch, capsys):
    """Nothing raises these yet (issue 21 items 3 and 5): a run whose collector gets one."""
    from iesp_tools import inprocess
    real = inprocess.run_scenario
    for kind, code in ((flags.SECURITY_ALARM, flags.EXIT_SECURITY_ALARM), (flags.LOST_NODE, flags.EXIT_LOST_NODE)):
        def seeded(*a, kind=kind, **kw):
            c = FlagCollector()
            c.raise_flag("run", "test_" + kind, kind, 1.0)
            return real(*a, flags=c, **kw)
        monkeypatch.setattr(inprocess, "run_scenario", seeded)
        assert inprocess.main([str(SCEN / "straight_side_wind_gust.yaml")]) == code
        assert f"test_{kind} ({flags.KIND_TEXT[kind]}): 1 x, first at t = 1.000 s" in capsys.readouterr().out


def test_run_scenario_sh_prints_the_flags_and_exits_with_the_flags_code(monkeypatch, tmp_path, capsys):
    """iesp_tools.run.main (run_scenario.sh) with the graph run replaced by its summary record."""
    from iesp_scenario.scenario import load_scenario
    from iesp_tools import inprocess, run as run_mod
    path = SCEN / "straight_side_wind_gust.yaml"
    summary = inprocess.run_scenario(load_scenario(path), record=False).summary.as_dict()
    for kind, code in ((None, 0), (flags.SECURITY_ALARM, 4), (flags.LOST_NODE, 5)):
        c = FlagCollector()
        c.raise_flag("controller", "yaw_rate_nan", flags.INPUT_INVALID, 0.5, 3)
        if kind:
            c.raise_flag("run", "test_" + kind, kind, 1.0)
        record = {"scenario": "x", "controller": "iesp", "summary": summary, "flags": c.records()}
        monkeypatch.setattr(run_mod, "run", lambda *a, record=record, **kw: (0, tmp_path, record))
        assert run_mod.main([str(path)]) == code
        out = capsys.readouterr().out
        assert "yaw_rate_nan (input invalid): 3 x, first at t = 0.500 s" in out
    # a run that did not complete keeps its own code
    monkeypatch.setattr(run_mod, "run", lambda *a, **kw: (1, tmp_path, record))
    assert run_mod.main([str(path)]) == 1
