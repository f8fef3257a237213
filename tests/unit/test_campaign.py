"""Campaigns: expansion, validation errors, the SQLite resume logic, the report's conclusions table
(on synthetic results) and an in-process campaign killed mid-way and resumed."""
import csv
import json
import os
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from iesp_tools.campaign import (CampaignError, Item, compare, export_csv, finished, load_campaign, main, open_db,
                                       read_results, record, write_scenarios)
from iesp_tools.campaign_report import axis_tables, conclusions, gated_out, write_report
from iesp_scenario.scenario import load_scenario, parse_scenario
from campaign_waits import kill_after_first_result

ROOT = Path(__file__).resolve().parents[2]
CAMPAIGNS = ROOT / "campaigns"


def campaign(tmp_path, vary, base=str(CAMPAIGNS / "smoke_base.yaml"), **top):
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump({"name": "t", "base": base, "vary": vary, **top}))
    return p


# ------------------------------------------------------------------ expansion

def test_paper_campaign_expands_into_the_section_5_matrix():
    meta, items = load_campaign(CAMPAIGNS / "paper.yaml")
    assert meta["name"] == "paper" and len(items) == 4 * 5 * (5 + 3 + 3) * 3
    assert len({it.name for it in items}) == len(items)
    speeds = {(it.params["trajectory"], it.params["speed_kmh"]) for it in items}
    assert ("straight", 250.0) in speeds and ("bend100", 95.0) in speeds and ("bend50", 65.0) in speeds
    assert ("bend100", 250.0) not in speeds
    # lateral acceleration asked by every bend speed below the car's limit (about 0.8 g)
    for traj, v in speeds:
        if traj != "straight":
            r = 100.0 if traj == "bend100" else 50.0
            assert (v / 3.6) ** 2 / r < 0.72 * 9.81, (traj, v)
    head = next(it for it in items if it.name == "bend100_95kmh_rr_mu0.05_iesp")
    assert head.data["burst"] == {"wheel": "RR", "time": 6.0, "deflation_duration": 3.0,
                                  "mu_long_burst": 0.05, "mu_trasv_burst": 0.05}
    assert head.data["initial_speed"] == pytest.approx(26.3889)
    # the stop aside: 3 m in 4 s of travel, at least 100 m: peak lateral acceleration 8 d / L^2 v^2 <= 0.16 g
    for it in items:
        if it.params["trajectory"] == "straight":
            shift = it.data["trajectory"]["segments"][1]
            v = it.data["initial_speed"]
            assert shift["kind"] == "lateral_shift" and shift["length"] >= 100.0
            assert 8 * 3.0 / shift["length"] ** 2 * v ** 2 < 0.16 * 9.81, it.name


def test_written_scenarios_run_alone_and_equal_the_expansion(tmp_path):
    _, items = load_campaign(CAMPAIGNS / "smoke.yaml")
    assert [it.name for it in items] == ["smoke_95kmh_rr_mu0.05_iesp", "smoke_95kmh_rr_mu0.05_none",
                                         "smoke_95kmh_rr_mu0.4_iesp", "smoke_95kmh_rr_mu0.4_none"]
    write_scenarios(items, tmp_path)
    for it in items:
        sc = load_scenario(it.path)        # reproducible alone: a valid scenario file in the campaign dir
        assert sc.name == it.name and sc.controller == it.params["controller"]
        (burst,) = sc.events_of("burst")
        assert burst.param("mu_long_burst") == burst.param("mu_trasv_burst") == it.params["mu_burst"]
        assert sc.duration == 4.0 and sc.trajectory_spec["segments"][1]["curvature_start"] == -0.01  # base path kept
        assert len(it.sha) == 64


def test_speeds_per_trajectory_torque_seed_and_no_burst(tmp_path):
    _, items = load_campaign(campaign(tmp_path, {
        "trajectory": ["straight", "bend50"], "speed_kmh": {"straight": [100, 250], "bend50": [40]},
        "burst_wheel": ["FL", "none"], "mu_burst": [0.2, 0.8], "max_engine_torque": [None, 200], "seed": [0, 3]}))
    # straight 2 speeds + bend50 1 speed; wheels: FL x 2 mu + none (once); 2 torques; 2 seeds
    assert len(items) == 3 * (2 + 1) * 2 * 2
    byname = {it.name: it for it in items}
    it = byname["straight_250kmh_noburst_iesp_T200_s3"]
    assert it.data["burst"] is None and it.data["car"]["max_engine_torque"] == 200.0 and it.data["seed"] == 3
    assert it.data["end"] == {"duration": 20.0, "stop_below_speed": 0.5}
    assert it.data["trajectory"]["segments"][1]["kind"] == "lateral_shift"
    assert "max_engine_torque" not in byname["bend50_40kmh_fl_mu0.2_iesp"].data["car"]
    assert byname["bend50_40kmh_fl_mu0.2_iesp"].data["burst"]["time"] == 6.0


# ------------------------------------------------------------------ validation

@pytest.mark.parametrize("vary, field, value", [
    ({"burst_wheel": ["FL", "XX"]}, "vary.burst_wheel[1]", "'XX'"),
    ({"mu_burst": [0.5, 2.0]}, "vary.mu_burst[1]", "2.0"),
    ({"mu_burst": []}, "vary.mu_burst", "[]"),
    ({"mu_burst": [0.2, 0.2]}, "vary.mu_burst", "[0.2, 0.2]"),
    ({"trajectory": ["bend5"]}, "vary.trajectory[0]", "'bend5'"),
    ({"trajectory": ["curve100"]}, "vary.trajectory[0]", "'curve100'"),
    ({"trajectory": ["bend100_right"]}, "vary.trajectory[0]", "'bend100_right'"),
    ({"burst_time": [0.2]}, "vary.burst_time[0]", "0.2"),
    ({"trajectory": ["straight", "bend50"], "speed_kmh": {"straight": [90]}}, "vary.speed_kmh.bend50", "None"),
    ({"speed_kmh": {"bend100": [90]}}, "vary.speed_kmh.bend100", "[90]"),
    ({"speed_kmh": ["fast"]}, "vary.speed_kmh[0]", "'fast'"),
    ({"controller": ["iesp", 3]}, "vary.controller[1]", "3"),
    ({"seed": [-1]}, "vary.seed[0]", "-1"),
    ({"speeds": [90]}, "vary.speeds", "[90]"),
    ({"speed_kmh": {"zz": [1]}}, "vary.speed_kmh.zz", "'zz'"),
    ({"speed_kmh": "fast"}, "vary.speed_kmh", "'fast'"),
    ({"mu_burst": [1.0e-300]}, "vary.mu_burst[0]", "1e-300"),       # the scenario's bound (iesp_common.limits)
    ({"seed": [1.5]}, "vary.seed[0]", "1.5"),
])
def test_invalid_campaign_names_file_field_and_value(tmp_path, vary, field, value):
    p = campaign(tmp_path, vary)
    with pytest.raises(CampaignError) as e:
        load_campaign(p)
    assert str(e.value).startswith(f"{p}: field '{field}' = {value}"), str(e.value)


def test_an_invalid_expanded_scenario_names_the_campaign_the_scenario_and_the_field(tmp_path):
    # a controller is checked by the scenario's own rule (scenario.controller_problem), already
    # at the campaign's vary list
    p = campaign(tmp_path, {"controller": ["iesp", "my_pkg/ my_exe"]})
    with pytest.raises(CampaignError) as e:
        load_campaign(p)
    assert str(e.value).startswith(f"{p}: field 'vary.controller[1]' = 'my_pkg/ my_exe': must be a registered "
                                   "controller (iesp, linear, none; entry-point group iesp.controllers)"), str(e.value)
    p = campaign(tmp_path, {"mu_burst": [0.3]}, base="missing.yaml")
    with pytest.raises(CampaignError, match=r"c.yaml: field 'base' = 'missing.yaml': cannot read"):
        load_campaign(p)
    base = yaml.safe_load((CAMPAIGNS / "smoke_base.yaml").read_text())
    base["initial_speed"] = 500.0
    (tmp_path / "b.yaml").write_text(yaml.safe_dump(base))
    with pytest.raises(CampaignError, match=r"field 'base' = 'b.yaml': invalid base scenario: .*b.yaml: "
                                            r"field 'initial_speed' = 500.0"):
        load_campaign(campaign(tmp_path, {}, base="b.yaml"))


def test_a_hostile_base_scenario_is_refused_by_the_yaml_limits(tmp_path):
    from hostile_scenarios import laughs
    (tmp_path / "b.yaml").write_text(laughs(9))
    with pytest.raises(CampaignError, match=r"c.yaml: field 'base' = 'b.yaml': cannot read the base scenario: "
                                            r".*b.yaml: refused: its aliases expand to"):
        load_campaign(campaign(tmp_path, {}, base="b.yaml"))


def test_the_cli_refuses_bad_input_without_a_traceback(tmp_path, capsys):
    p = campaign(tmp_path, {"burst_wheel": ["LF"]})
    assert main(["run", str(p), "--mode", "inprocess", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"iesp-campaign: {p}: field 'vary.burst_wheel[0]' = 'LF'") and "Traceback" not in err
    assert not (tmp_path / "out").exists()          # nothing written before the campaign is valid
    assert main(["run", str(tmp_path / "nope.yaml")]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert main(["report", str(tmp_path)]) == 2
    assert "no results.sqlite" in capsys.readouterr().err


# ------------------------------------------------------------------ resume logic

def row(name, sha, status="ok", mode="inprocess", **kw):
    base = {"name": name, "trajectory": "none", "speed_kmh": 95.0, "burst_wheel": "RR", "mu_burst": 0.05,
            "max_engine_torque": None, "controller": "iesp", "seed": 0, "status": status, "exit_code": 0,
            "mode": mode, "scenario_sha": sha, "session": "s1", "max_abs_beta_deg": 1.0, "spin": 0,
            "max_trajectory_error": 0.1}
    return {**base, **kw}


def test_finished_means_ok_with_the_same_file_and_mode(tmp_path):
    db = open_db(tmp_path / "r.sqlite")
    items = [Item(f"s{i}", {}, {}, sha=f"h{i}") for i in range(5)]
    record(db, row("s0", "h0"))
    record(db, row("s1", "h1", status="failed", exit_code=1))     # failed: run again
    record(db, row("s2", "OLD"))                                   # the scenario file changed: run again
    record(db, row("s3", "h3", mode="graph"))                      # another mode: run again
    assert finished(db, items, "inprocess") == {"s0"}
    assert finished(db, items, "graph") == {"s3"}
    assert finished(db, items, "inprocess", code="another code version") == set()   # code changed: rerun all
    record(db, row("s1", "h1"))                                    # a rerun replaces the row
    assert finished(db, items, "inprocess") == {"s0", "s1"}
    assert len(read_results(db)) == 4
    db.close()
    db = open_db(tmp_path / "r.sqlite")                            # persisted, reopened
    assert finished(db, items, "inprocess") == {"s0", "s1"}


def test_compare_is_exact_and_names_what_differs(tmp_path, capsys):
    for d, beta in (("a", 2.25), ("b", 2.25 + 2**-50)):     # one ulp-sized difference in one run
        (tmp_path / d).mkdir()
        db = open_db(tmp_path / d / "results.sqlite")
        record(db, row("s0", "h0", max_abs_beta_deg=1.5))
        record(db, row("s1", "h1", max_abs_beta_deg=beta))
        record(db, row("s2", "h2", status="failed", exit_code=1))   # not finished: not compared
        db.close()
    assert compare(tmp_path / "a", tmp_path / "a") == 0
    assert "2 runs finished in both" in capsys.readouterr().out
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 1
    out = capsys.readouterr().out
    assert "1 the same to the last bit in every metric" in out and "s1: max_abs_beta_deg 2.25 vs 2.250000000000001" in out
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "nowhere")]) == 2
    assert "nowhere: no results.sqlite or results.csv" in capsys.readouterr().err


def test_compare_with_a_tolerance_fails_on_a_spin_verdict_or_a_calm_run_not_on_a_spinning_one(tmp_path, capsys):
    """--rtol: the same spin verdict in every run and non-spinning runs within the tolerance; a
    spinning run's (chaotic) metrics beyond it are listed, not failed. A kept results.csv reads too."""
    def campaign(d, **runs):
        (tmp_path / d).mkdir()
        db = open_db(tmp_path / d / "results.sqlite")
        for name, over in runs.items():
            record(db, row(name, "h" + name, **over))
        db.close()
    campaign("a", calm={"max_trajectory_error": 1.0, "spin": 0}, wild={"max_trajectory_error": 9.0, "spin": 1})
    campaign("b", calm={"max_trajectory_error": 1.0 + 1e-9, "spin": 0}, wild={"max_trajectory_error": 7.0, "spin": 1})
    campaign("c", calm={"max_trajectory_error": 1.0 + 1e-5, "spin": 0}, wild={"max_trajectory_error": 9.0, "spin": 1})
    campaign("d", calm={"max_trajectory_error": 1.0, "spin": 1}, wild={"max_trajectory_error": 9.0, "spin": 1})
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b"), "--rtol", "1e-6"]) == 0
    out = capsys.readouterr().out
    assert "spin verdict: 2 of 2 the same" in out and "wild: max_trajectory_error 9.0 vs 7.0" in out
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "b")]) == 1       # exact by default
    capsys.readouterr()
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "c"), "--rtol", "1e-6"]) == 1
    assert "calm: max_trajectory_error 1.0 vs 1.00001" in capsys.readouterr().out
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "d"), "--rtol", "1e-6"]) == 1
    assert "differs in calm" in capsys.readouterr().out
    with open_db(tmp_path / "a" / "results.sqlite") as db:                         # as kept: CSV only
        (tmp_path / "kept").mkdir()
        export_csv(db, tmp_path / "kept" / "results.csv")
    assert main(["compare", str(tmp_path / "a"), str(tmp_path / "kept")]) == 0
    assert "2 the same to the last bit" in capsys.readouterr().out


def test_compare_against_a_kept_result_of_an_older_version_compares_the_columns_both_have(tmp_path, capsys):
    """A results.csv / results.sqlite kept before the issue-17 metrics has no spin_speed, heading_spin,
    ... columns: compare uses the others and says which it left out; a differing old metric still fails."""
    new = ("spin_speed", "heading_spin", "heading_spin_time", "road_departure", "departure_time", "max_departure")
    (tmp_path / "a").mkdir()
    with open_db(tmp_path / "a" / "results.sqlite") as db:
        record(db, row("s0", "h0", max_trajectory_error=0.5, road_departure=0, max_departure=0.0))
        record(db, row("s1", "h1", max_trajectory_error=2.0, road_departure=1, max_departure=1.13,
                       departure_time=7.5))
        export_csv(db, tmp_path / "a.csv")
    for kind in ("csv", "sqlite"):
        old = tmp_path / f"old_{kind}"
        old.mkdir()
        with (tmp_path / "a.csv").open(newline="") as f:
            rows = list(csv.DictReader(f))
        cols = [c for c in rows[0] if c not in new]
        if kind == "csv":
            with (old / "results.csv").open("w", newline="") as f:
                w = csv.DictWriter(f, cols, extrasaction="ignore")
                w.writeheader()
                w.writerows(rows)
        else:   # a table of the old module: only the old columns (read_results must not ask for others)
            with sqlite3.connect(tmp_path / "a" / "results.sqlite") as db:
                values = db.execute(f"SELECT {', '.join(cols)} FROM results").fetchall()
            with sqlite3.connect(old / "results.sqlite") as db:
                db.execute(f"CREATE TABLE results ({', '.join(cols)})")
                db.executemany(f"INSERT INTO results VALUES ({', '.join('?' * len(cols))})", values)
        assert main(["compare", str(old), str(tmp_path / "a"), "--rtol", "1e-6"]) == 0, kind
        out = capsys.readouterr().out
        assert f"not compared: {', '.join(new)} (missing in {old}" in out, out
        assert "2 the same within 1e-06 relative in every metric (duration, " in out and "max_departure)" not in out
    with sqlite3.connect(tmp_path / "old_sqlite" / "results.sqlite") as db:
        db.execute("UPDATE results SET max_trajectory_error = 2.5 WHERE name = 's1'")
    assert main(["compare", str(tmp_path / "old_sqlite"), str(tmp_path / "a"), "--rtol", "1e-6"]) == 1
    assert "s1: max_trajectory_error 2.5 vs 2.0" in capsys.readouterr().out


# ------------------------------------------------------------------ conclusions table

def synthetic(**over):
    """Result rows for which every claim of the paper holds; ``over`` = {name: changes}."""
    rows = []
    for wheel in ("FL", "FR", "RL", "RR"):
        for traj, v in (("straight", 160.0), ("straight", 250.0), ("bend100", 95.0)):
            for ctrl in ("iesp", "none"):
                spin = ctrl == "none" and (wheel in ("RL", "RR") or traj == "bend100")
                err = {"iesp": 0.5, "none": 5.0}[ctrl]
                name = f"{traj}_{v:g}_{wheel}_{ctrl}"
                r = row(name, "h", trajectory=traj, speed_kmh=v, burst_wheel=wheel, controller=ctrl, spin=int(spin),
                        max_abs_beta_deg=200.0 if spin else 2.0, max_trajectory_error=err,
                        spin_time=7.0 if spin else None, spin_speed=20.0 if spin else None, heading_spin=int(spin),
                        road_departure=int(err > 0.87), max_departure=max(err - 0.87, 0.0))
                r.update(over.get(name, {}))
                rows.append(r)
    return rows


def verdicts(rows):
    return {c["claim"].split(":")[0] + ":" + c["claim"].split(":")[1][:30]: c["verdict"] for c in conclusions(rows)}


def test_conclusions_all_pass_on_results_that_match_the_paper():
    checks = conclusions(synthetic())
    assert [c["verdict"] for c in checks] == ["PASS"] * len(checks), checks
    assert len(checks) == 8


@pytest.mark.parametrize("name, change, claim", [
    ("bend100_95_FL_iesp", {"spin": 1}, "front burst: IESP avoids the spin"),
    ("straight_160_FR_iesp", {"max_trajectory_error": 2.6}, "front burst: IESP at least halves"),   # both rows
    ("straight_160_FR_none", {"max_trajectory_error": 0.9}, "front burst: IESP at least halves the max trajectory error (every"),
    ("straight_160_RL_iesp", {"spin": 1}, "rear burst: IESP avoids the spin"),
    ("straight_160_RR_iesp", {"max_trajectory_error": 1.2}, "rear burst, straight road below 250"),
    ("bend100_95_RR_iesp", {"max_abs_beta_deg": 5.2}, "headline case (100 m bend, 95 km/h, RR, mu 0.05), IESP: max |beta|"),
    ("bend100_95_RR_iesp", {"max_trajectory_error": 0.8}, "headline case, IESP: max trajectory error"),
    ("bend100_95_RR_none", {"spin": 0}, "headline case, without IESP"),
])
def test_each_claim_fails_alone_on_the_result_that_breaks_it(name, change, claim):
    checks = conclusions(synthetic(**{name: change}))
    failed = [c["claim"] for c in checks if c["verdict"] == "FAIL"]
    assert failed and all(f.startswith(claim) for f in failed), failed
    assert len(failed) == 1 or claim == "front burst: IESP at least halves"


def test_front_pairs_match_on_the_path_axes_too():
    """A campaign varying a dotted path axis (the validation set's burst.deflation_duration) pairs each
    IESP run with the run without control of the same deflation, not with the last one listed."""
    rows = []
    for d, (e_iesp, e_none) in ((0.1, (1.5, 4.0)), (1.0, (0.4, 1.2))):   # each halved against its own pair only
        for ctrl, err in (("iesp", e_iesp), ("none", e_none)):
            r = row(f"straight_160_FR_{ctrl}_d{d:g}", "h", trajectory="straight", speed_kmh=160.0, burst_wheel="FR",
                    controller=ctrl, max_trajectory_error=err)
            r["burst.deflation_duration"] = d
            rows.append(r)
    big = next(c for c in conclusions(rows) if c["claim"].endswith("(pairs where the no-IESP error exceeds 1 m)"))
    assert big["verdict"] == "PASS" and big["measured"].startswith("halved in 2/2 pairs"), big


def test_a_whole_event_as_an_axis_names_its_scenarios_by_its_values_and_gets_a_table_in_the_report(tmp_path):
    """The fault campaign's axis (campaigns/faults.yaml): events.0 replaced by each fault."""
    faults = [{"type": "sensor_offset", "time": 4.0, "sensor": "yaw_rate", "offset": 0.0, "duration": 10.0},
              {"type": "sensor_stuck", "time": 4.0, "sensor": "ay", "duration": 10.0}]
    base = ROOT / "scenarios" / "paper_bend100_rr_burst_yaw_drift_iesp.yaml"
    _, items = load_campaign(campaign(tmp_path, {"controller": ["iesp", "none"], "events.0": faults}, base=str(base)))
    names = sorted(it.name for it in items)
    # the values by key, type first: the name does not depend on the order a file writes them in
    assert names[0] == "paper_bend100_rr_burst_yaw_drift_iesp_95kmh_rr_mu0.05_iesp_events.0-sensor_offset-10-0-yaw_rate-4"
    assert [it.data["events"] for it in items if it.name.endswith("sensor_stuck-10-ay-4")][0] == [faults[1]]
    rows = []
    for it in items:
        r = row(it.name, "h", controller=it.params["controller"], max_trajectory_error=0.3,
                road_departure=int("stuck" in it.name and it.params["controller"] == "iesp"),
                flags=int("stuck" in it.name))
        r["events.0"] = it.params["events.0"]
        rows.append(r)
    text = "\n".join(axis_tables(rows))
    assert "### `events.0`" in text
    offset, stuck = ("`{duration: 10.0, offset: 0.0, sensor: yaw_rate, time: 4.0, type: sensor_offset}`",
                     "`{duration: 10.0, sensor: ay, time: 4.0, type: sensor_stuck}`")   # as the file (sorted here)
    assert f"| {offset} | 0 / 0 / 0 of 1, 0.30 m, flagged 0 | 0 / 0 / 0 of 1, 0.30 m, flagged 0 |" in text
    assert f"| {stuck} | 0 / 0 / 1 of 1, 0.30 m, flagged 1 | 0 / 0 / 0 of 1, 0.30 m, flagged 1 |" in text
    assert axis_tables([r for r in rows if "offset" in r["name"]]) == []      # one value: no table


def test_conclusions_ignore_250kmh_on_the_straight_failed_runs_and_say_na():
    rows = synthetic(**{"straight_250_RR_iesp": {"max_trajectory_error": 9.0},
                        "straight_160_RL_iesp": {"status": "failed", "max_trajectory_error": 9.0}})
    assert all(c["verdict"] == "PASS" for c in conclusions(rows))
    rear_straight = next(c for c in conclusions(rows) if c["claim"].startswith("rear burst, straight"))
    assert rear_straight["measured"].startswith("1/1 runs within 1 m")     # RR 160 only: RL 160 failed, 250 excluded
    only_rear = [r for r in synthetic() if r["burst_wheel"] in ("RL", "RR") and r["trajectory"] == "straight"]
    v = {c["claim"]: c["verdict"] for c in conclusions(only_rear)}
    assert v["front burst: IESP avoids the spin"] == "n/a"
    assert v["rear burst: IESP avoids the spin"] == "PASS"


def test_report_is_written_with_figures_and_says_where_it_differs(tmp_path):
    db = open_db(tmp_path / "results.sqlite")
    for r in synthetic(bend100_95_RR_iesp={"max_abs_beta_deg": 5.2}):
        record(db, r)
    db.close()
    path = write_report(tmp_path)
    text = path.read_text()
    assert "| headline case (100 m bend, 95 km/h, RR, mu 0.05), IESP: max abs" not in text  # '|' escaped
    assert "5.20 deg | FAIL |" in text
    assert "## Where this project differs from the paper" in text and "this project measures 5.20 deg" in text
    for png in ("max_beta.png", "max_error.png", "spin_rate.png", "heading_spin_rate.png", "departure_rate.png",
                "straight_rear_error.png"):
        assert (tmp_path / png).stat().st_size > 1000 and f"]({png})" in text
    assert (tmp_path / "results.csv").read_text().count("\n") == 1 + 24
    # per controller: 12 runs each; none spins in its 6 rear runs and 2 front bend100 runs = 8, all 12
    # of them depart (5 m error); the IESP's 0.5 m stays in the lane; onset speed 20 m/s = 72 km/h
    assert "| iesp | 12 | 0 | 0 | 0 |  | 2.00 | 0.50 | 0.50 | 0.00 |" in text
    assert "| none | 12 | 8 | 8 | 12 | 72 | 200.00 | 5.00 | 5.00 | 4.13 |" in text
    # per group: beta / heading / departures of the runs; straight front: none departs 4 of 4, spins 0
    assert "| straight front | 0 / 0 / 0 of 4 | 0 / 0 / 4 of 4 |" in text
    assert "| bend100 rear | 0 / 0 / 0 of 2 | 2 / 2 / 2 of 2 |" in text
    assert "None: every run whose |beta| passed 90 deg did so above the speed gate." in text


def test_the_report_lists_the_runs_the_speed_gate_took_out_and_shows_the_heading_criterion():
    """A run with max |beta| 150 deg and no (speed-gated) spin passed 90 deg only below 5 m/s: it is
    listed; a rear IESP run with a heading spin but no beta spin is counted beside the verdict."""
    rows = synthetic(straight_160_RL_iesp={"heading_spin": 1},
                     straight_250_RR_iesp={"max_abs_beta_deg": 150.0, "final_speed": 1.0})
    assert [r["name"] for r in gated_out(rows)] == ["straight_250_RR_iesp"]
    checks = {c["claim"]: c for c in conclusions(rows)}
    rear = checks["rear burst: IESP avoids the spin"]
    assert rear["verdict"] == "PASS" and "heading criterion: 1/6" in rear["measured"]
    assert "heading criterion: 0/6" in checks["front burst: IESP avoids the spin"]["measured"]
    assert "bend100_95_RR_none at 7.0 s, 72 km/h" in checks["headline case, without IESP: the car spins"]["measured"]


def test_report_names_the_code_version_and_warns_when_there_are_two(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "campaign.json").write_text(json.dumps({"name": "paper", "source": "campaigns/paper.yaml",
                                                       "base": str(tmp_path / "scenarios" / "base.yaml"),
                                                       "git": "0123abc"}))
    db = open_db(tmp_path / "results.sqlite")
    rows = synthetic()
    for i, r in enumerate(rows):
        record(db, {**r, "code_sha": "a" * 64 if i else "b" * 64})
    db.close()
    text = write_report(tmp_path).read_text()
    assert "base scenario `scenarios/base.yaml`" in text                     # shown relative to the cwd
    assert "code `aaaaaaaaaaaa`, `bbbbbbbbbbbb`" in text and "come from 2 versions of the code" in text
    db = open_db(tmp_path / "results.sqlite")
    db.execute("UPDATE results SET code_sha = ?", ("a" * 64,))
    db.commit()
    db.close()
    text = write_report(tmp_path).read_text()
    assert "code `aaaaaaaaaaaa` (column" in text and "versions of the code" not in text
    assert "calibration files), git `0123abc`. 24 of" in text


# ------------------------------------------------------------------ in-process campaign: kill and resume

@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_inprocess_campaign_killed_mid_way_resumes_without_running_anything_twice(tmp_path, sig):
    out = tmp_path / "c"
    camp = campaign(tmp_path, {"mu_burst": [0.05, 0.4], "controller": ["iesp", "none"], "seed": [1, 2]},
                    timeout=300)   # 8 runs of 4 s, one worker: seven runs of margin for the kill
    total = 8
    cmd = [sys.executable, "-m", "iesp_tools.campaign", "run", str(camp),
           "--mode", "inprocess", "--workers", "1", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT / "src" / p) for p in os.listdir(ROOT / "src")]
                                                        + [os.environ.get("PYTHONPATH", "")])}
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    try:
        killed = kill_after_first_result(p, out, sig, 300)
        text = p.communicate(timeout=120)[0]
    finally:
        p.kill()
    assert killed, f"the campaign ended (code {p.returncode}) before its first result could be seen:\n{text}"
    if sig == signal.SIGTERM:
        assert p.returncode == 130 and "rerun the same command to resume" in text, text
    with sqlite3.connect(out / "results.sqlite") as db:
        first = {r[0] for r in db.execute("SELECT name FROM results WHERE status = 'ok'")}
    assert 1 <= len(first) < total, (len(first), text)
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"{len(first)} already done, {total - len(first)} to run" in r.stdout
    with sqlite3.connect(out / "results.sqlite") as db:
        rows = db.execute("SELECT name, session FROM results WHERE status = 'ok'").fetchall()
        ends = db.execute("SELECT name, count(*) FROM events WHERE event = 'end' GROUP BY name").fetchall()
        sessions = [s for (s,) in db.execute("SELECT DISTINCT session FROM events ORDER BY time")]
        second_starts = {n for (n,) in db.execute("SELECT name FROM events WHERE event = 'start' AND session = ?",
                                                   (sessions[-1],))}
    assert len(rows) == total and all(c == 1 for _, c in ends), ends    # each scenario finished exactly once
    assert f"{total} already done, 0 to run" in subprocess.run(cmd, capture_output=True, text=True, env=env,
                                                               timeout=300).stdout
    assert not (second_starts & first)                                  # nothing finished was run again
    assert (out / "results.csv").read_text().count("\n") == total + 1


def test_a_second_campaign_in_the_same_directory_is_refused(tmp_path, capsys):
    import fcntl
    out = tmp_path / "c"
    out.mkdir()
    with (out / ".lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert main(["run", str(CAMPAIGNS / "smoke.yaml"), "--mode", "inprocess", "--out", str(out)]) == 2
    assert "another iesp-campaign is running in this directory" in capsys.readouterr().err


def test_the_code_fingerprint_is_stable_and_sees_a_source_change(tmp_path, monkeypatch):
    from iesp_tools import campaign as c
    a = c.code_fingerprint()
    assert a == c.code_fingerprint() and len(a) == 64
    # a copy of iesp_abs with one byte changed is another code version
    import shutil
    import importlib
    pkg = Path(importlib.import_module("iesp_abs").__file__).resolve().parent
    shutil.copytree(pkg.parent, tmp_path / "abs", ignore=shutil.ignore_patterns("__pycache__"))
    f = tmp_path / "abs" / "iesp_abs" / "abs.py"
    f.write_text(f.read_text() + "\n# changed\n")
    monkeypatch.syspath_prepend(str(tmp_path / "abs"))
    for m in [m for m in sys.modules if m.startswith("iesp_abs")]:
        monkeypatch.delitem(sys.modules, m)
    assert c.code_fingerprint() != a


# ------------------------------------------------------------------ dotted-path axes

def test_any_scenario_field_is_an_axis_by_its_dotted_path(tmp_path):
    p = campaign(tmp_path, {"controller": ["iesp"], "road.mu": [0.9, 0.6],
                            "trajectory.segments.1.radius": [-100.0, -80.0], "burst.deflation_duration": [0.1]})
    meta, items = load_campaign(p)
    assert len(items) == 4
    got = {(it.params["road.mu"], it.params["trajectory.segments.1.radius"]) for it in items}
    assert got == {(0.9, -100.0), (0.9, -80.0), (0.6, -100.0), (0.6, -80.0)}
    for it in items:   # set in the scenario file itself, and validated as such
        sc = parse_scenario(it.data, "x", CAMPAIGNS)
        assert sc.road_mu == it.params["road.mu"] and it.data["burst"]["deflation_duration"] == 0.1
        assert it.data["trajectory"]["segments"][1]["radius"] == it.params["trajectory.segments.1.radius"]
        for part in (f"_road.mu{it.params['road.mu']:g}", "_burst.deflation_duration0.1",
                     f"_trajectory.segments.1.radius{it.params['trajectory.segments.1.radius']:g}"):
            assert part in it.name, it.name
    assert len({it.name for it in items}) == 4


@pytest.mark.parametrize("vary,field,why", [
    ({"road.nope": [1]}, "vary.road.nope", "the base scenario has no field road.nope"),
    ({"trajectory.segments.9.length": [1.0]}, "vary.trajectory.segments.9.length", "no field trajectory.segments.9"),
    ({"Road-Mu": [1]}, "vary.Road-Mu", "unknown key: neither a named axis"),
    ({"speed_kmh": [95], "initial_speed": [20.0]}, "vary.initial_speed", "the named axis vary.speed_kmh sets initial_speed"),
    ({"road.mu": [0.5, 0.5]}, "vary.road.mu", "has duplicate values"),
])
def test_a_bad_dotted_axis_is_refused_naming_it(tmp_path, vary, field, why):
    with pytest.raises(CampaignError) as e:
        load_campaign(campaign(tmp_path, vary))
    assert f"field '{field}'" in str(e.value) and why in str(e.value), str(e.value)


@pytest.mark.parametrize("text, field, why", [
    ("vary: {controller: [none], 0: [1]}", "vary.0", "unknown key: neither a named axis"),
    ("vary: {road.mu: [2020-01-01]}", "vary.road.mu", "must hold plain values"),
    ("vary: {road.mu: [!!binary aGk=]}", "vary.road.mu", "must hold plain values"),
    ("vary: {road.mu: [{1: 2, a: 3}]}", "vary.road.mu", "must hold plain values"),
    ("vary: {0: [1], controller: [iesp]}\ncases: [{0: [2], controller: [none]}]", "cases[0].0",
     "is an axis of vary already"),
    # a bend preset at 0 km/h divided by the speed (ZeroDivisionError), a road.mu axis value that is no
    # number reached float() in the bend-speed check first (ValueError, TypeError)
    ("vary: {trajectory: [bend100], speed_kmh: [0]}", "vary.speed_kmh", "a bend preset needs a speed above 0"),
    ("vary: {trajectory: [bend100], speed_kmh: [60], road.mu: [x]}", "road.mu", "'x'"),
    ("vary: {trajectory: [bend100], speed_kmh: [60], road.mu: [null]}", "road.mu", "None"),
])
def test_a_key_or_value_of_no_scenario_field_is_a_campaign_error(tmp_path, text, field, why):
    """Found by fuzzing (tests/unit/test_fuzz_loaders.py): a vary key that is not a string raised
    TypeError (in the dotted-path match, or in sorting the keys a case shares with vary), a dotted
    axis value that JSON cannot write (a date, bytes, a mapping with a number key) TypeError."""
    p = tmp_path / "c.yaml"
    p.write_text(f"name: t\nbase: {CAMPAIGNS / 'smoke_base.yaml'}\n{text}\n")
    with pytest.raises(CampaignError) as e:
        load_campaign(p)
    assert str(e.value).startswith(str(p)) and f"field '{field}'" in str(e.value) and why in str(e.value), str(e.value)


def test_a_dotted_value_the_scenario_refuses_names_the_scenario_and_the_field(tmp_path):
    with pytest.raises(CampaignError) as e:
        load_campaign(campaign(tmp_path, {"road.mu": [0.9, 7.0]}))
    assert "road.mu=7.0" in str(e.value) and "field 'road.mu' = 7.0" in str(e.value), str(e.value)


def test_dotted_axes_are_stored_as_json_and_read_back_as_columns(tmp_path):
    out = tmp_path / "c"
    camp = campaign(tmp_path, {"controller": ["none"], "mu_burst": [0.4], "road.mu": [0.9, 0.7]})
    assert main(["run", str(camp), "--mode", "inprocess", "--workers", "1", "--out", str(out)]) == 0
    db = open_db(out / "results.sqlite")
    cols = {r[1] for r in db.execute("PRAGMA table_info(results)")}
    assert "road.mu" not in cols and "params" in cols           # a new axis is no new column
    rows = read_results(db)
    db.close()
    assert sorted(r["road.mu"] for r in rows) == [0.7, 0.9] and all(r["status"] == "ok" for r in rows)
    assert all(json.loads(r["params"])["road.mu"] == r["road.mu"] for r in rows)
    # a lower road mu on the same bend: a larger error or beta (the axis reached the plant)
    by = {r["road.mu"]: r for r in rows}
    assert (by[0.7]["max_trajectory_error"], by[0.7]["max_abs_beta_deg"]) != (by[0.9]["max_trajectory_error"],
                                                                            by[0.9]["max_abs_beta_deg"])
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert "road.mu" in header and "params" not in header


def test_the_campaign_records_the_git_commit_of_its_source_tree():
    """campaign.json's ``git``: this checkout's HEAD (the report's first lines quote it)."""
    from iesp_tools.campaign import git_commit
    import iesp_tools
    src = Path(iesp_tools.__file__).resolve().parents[1]
    head = subprocess.run(["git", "-C", str(src), "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                          timeout=30)
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    assert git_commit().split()[0] == head.stdout.strip()


# ------------------------------------------------------------------ bend presets, burst time, cases

def test_bend_presets_any_radius_right_or_left_and_the_paper_bends_unchanged(tmp_path):
    _, items = load_campaign(campaign(tmp_path, {"trajectory": ["bend100", "bend75_left", "bend150"],
                                                 "speed_kmh": {"bend100": [95], "bend75_left": [80],
                                                               "bend150": [110]}, "controller": ["none"]}))
    by = {it.params["trajectory"]: it.data for it in items}
    seg = {t: d["trajectory"]["segments"] for t, d in by.items()}
    assert seg["bend100"][0] == {"kind": "clothoid", "length": 80.0, "curvature_start": 0.0, "curvature_end": -0.01}
    assert seg["bend100"][1]["radius"] == -100.0 and by["bend100"]["burst"]["time"] == 6.0
    assert seg["bend75_left"][1]["radius"] == 75.0 and seg["bend75_left"][0]["curvature_end"] == 1.0 / 75.0
    assert seg["bend150"][1]["radius"] == -150.0 and seg["bend150"][0]["length"] == 120.0
    for it in items:   # each a valid scenario on a path of that curvature
        sc = parse_scenario(it.data, it.name, CAMPAIGNS)
        assert sc.trajectory_spec["segments"][1]["curvature_start"] == pytest.approx(
            {"bend100": -0.01, "bend75_left": 1 / 75, "bend150": -1 / 150}[it.params["trajectory"]])


@pytest.mark.parametrize("vary, field, why", [
    # 85 km/h on 75 m: 0.76 g, beyond 90 % of 0.805 g
    ({"trajectory": ["bend75"], "speed_kmh": [85]}, "vary.speed_kmh", "0.76 g on the 75 m bend is beyond 90%"),
    # 60 km/h on 100 m on snow (mu 0.2): 0.28 g, the limit there 0.18 g
    ({"trajectory": ["bend100"], "speed_kmh": [60], "road.mu": [0.2]}, "vary.speed_kmh", "lateral limit on road mu 0.2"),
    # 60 km/h on 150 m: the entry takes 7.2 s, the burst at 6 s would be in it
    ({"trajectory": ["bend150"], "speed_kmh": [60]}, "vary.burst_time", "at least 1 s into the arc"),
    ({"burst_time": [4.0]}, "vary.burst_time", "a burst time needs a trajectory preset"),
])
def test_a_bend_the_car_cannot_take_or_a_burst_before_the_arc_is_refused(tmp_path, vary, field, why):
    with pytest.raises(CampaignError) as e:
        load_campaign(campaign(tmp_path, {"controller": ["none"], **vary}))
    assert f"field '{field}'" in str(e.value) and why in str(e.value), str(e.value)


def test_burst_time_moves_the_burst_the_speed_holder_and_the_straights_braking(tmp_path):
    # (60 km/h on 150 m: the entry takes 7.2 s, so the burst at 9 s is 1.8 s into the arc)
    _, items = load_campaign(campaign(tmp_path, {"trajectory": ["straight", "bend150"], "burst_time": [9.0],
                                                 "speed_kmh": {"straight": [110], "bend150": [60]},
                                                 "controller": ["none"]}))
    by = {it.params["trajectory"]: it for it in items}
    st, bd = by["straight"].data, by["bend150"].data
    assert st["burst"]["time"] == 9.0 and st["pedals"]["speed_holder"]["until"] == 9.0
    assert st["pedals"]["schedule"][1:] == [[10.0, 0.0, 0.0], [11.0, 0.0, 0.25]]
    assert st["trajectory"]["segments"][0]["length"] == pytest.approx(110 / 3.6 * 10.2, abs=1e-3)
    assert st["end"]["duration"] == 26.0 and bd["end"]["duration"] == 23.0
    assert bd["burst"]["time"] == 9.0 and bd["pedals"]["speed_holder"]["until"] == 9.0
    assert by["straight"].name == "straight_110kmh_rr_mu0.05_none_tb9"


def test_cases_are_a_union_of_products_with_the_shared_axes(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump({"name": "t", "base": str(CAMPAIGNS / "smoke_base.yaml"),
                                 "vary": {"controller": ["iesp", "none"], "burst_wheel": ["RL", "RR"]},
                                 "cases": [{"trajectory": ["straight"], "speed_kmh": [110, 180]},
                                           {"trajectory": ["bend150"], "speed_kmh": [50], "burst_time": [10.0],
                                            "road.condition": ["snow"], "road.mu": [0.2]},
                                           {"trajectory": ["straight"], "speed_kmh": [110]}]}))   # again: once
    _, items = load_campaign(p)
    assert len(items) == 2 * 2 * (2 + 1) and len({it.name for it in items}) == len(items)
    snow = [it for it in items if it.params["trajectory"] == "bend150"]
    assert len(snow) == 4 and all(it.data["road"] == {"condition": "snow", "mu": 0.2} for it in snow)
    assert all(it.data["road"]["mu"] == 0.9 for it in items if it.params["trajectory"] == "straight")


@pytest.mark.parametrize("top, field, why", [
    ({"vary": {"controller": ["none"]}, "cases": [{"controller": ["iesp"]}]}, "cases[0].controller",
     "is an axis of vary already"),
    ({"cases": [{"controller": ["none"]}, {"speed_kmh": ["x"]}]}, "cases[1].speed_kmh[0]", "'x'"),
    ({"cases": [{"controller": ["none"]}, {"road.nope": [1]}]}, "cases[1].road.nope", "no field road.nope"),
    ({"cases": []}, "cases", "[]"),
    ({"cases": [{"trajectory": ["bend75"], "speed_kmh": [95], "controller": ["none"]}]}, "cases[0].speed_kmh",
     "beyond 90%"),
])
def test_bad_cases_are_refused_naming_the_case(tmp_path, top, field, why):
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump({"name": "t", "base": str(CAMPAIGNS / "smoke_base.yaml"), **top}))
    with pytest.raises(CampaignError) as e:
        load_campaign(p)
    assert f"field '{field}'" in str(e.value) and why in str(e.value), str(e.value)


def test_the_validation_campaign_is_held_out_of_the_paper_matrix():
    _, paper = load_campaign(CAMPAIGNS / "paper.yaml")
    _, val = load_campaign(CAMPAIGNS / "validation.yaml")
    assert 150 <= len(val) <= 300
    key = lambda it: (it.data["trajectory"]["segments"][1].get("radius"), it.params["speed_kmh"],
                      it.params["burst_wheel"], it.params["mu_burst"], it.data["road"]["mu"],
                      it.data["burst"]["deflation_duration"], it.data["burst"]["time"])
    assert not {key(it) for it in paper} & {key(it) for it in val}
    radii = {it.data["trajectory"]["segments"][1].get("radius") for it in val if it.params["trajectory"] != "straight"}
    assert {75.0, -75.0, 150.0, -150.0} <= radii
    assert {it.data["road"]["condition"] for it in val} == {"dry", "wet", "snow"}
    assert 0.1 in {it.data["burst"]["deflation_duration"] for it in val}
    assert {it.params["burst_wheel"] for it in val} == {"FL", "FR", "RL", "RR"}


# ------------------------------------------------------------------ truth mode

def test_truth_is_refused_in_graph_mode_and_for_a_controller_without_it(tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    assert main(["run", str(CAMPAIGNS / "smoke.yaml"), "--truth", "--out", str(out)]) == 2
    assert "--truth with --mode graph: the true states exist only in-process" in capsys.readouterr().err
    assert not out.exists()                                     # nothing written
    from iesp_common import controllers
    monkeypatch.setattr(controllers, "supports_truth", lambda ctl: type(ctl).__name__ != "NoControl")
    assert main(["run", str(CAMPAIGNS / "smoke.yaml"), "--mode", "inprocess", "--truth", "--out", str(out)]) == 2
    assert "field 'vary.controller' = 'none': NoControl does not take the true states" in capsys.readouterr().err
    assert not out.exists()


def test_a_truth_campaign_records_its_mode_and_never_mixes_with_estimates(tmp_path):
    out = tmp_path / "c"
    camp = campaign(tmp_path, {"controller": ["iesp"], "mu_burst": [0.05]})
    assert main(["run", str(camp), "--mode", "inprocess", "--truth", "--out", str(out)]) == 0
    db = open_db(out / "results.sqlite")
    (truth_row,) = read_results(db)
    assert truth_row["mode"] == "inprocess-truth" and truth_row["status"] == "ok"
    assert json.loads((out / "campaign.json").read_text())["mode"] == "inprocess-truth"
    # the same directory without --truth: the run is not taken as done, it runs again with estimates
    assert main(["run", str(camp), "--mode", "inprocess", "--out", str(out)]) == 0
    (est_row,) = read_results(db)
    db.close()
    assert est_row["mode"] == "inprocess" and est_row["session"] != truth_row["session"]
    # each row is its own mode's run (the controller may be passive here, so the two can be equal)
    from iesp_scenario.scenario import load_scenario
    from iesp_tools.inprocess import run_scenario
    sc = load_scenario(out / "scenarios" / f"{est_row['name']}.yaml")
    for row, truth in ((est_row, False), (truth_row, True)):
        s = run_scenario(sc, record=False, truth=truth).summary
        assert row["max_abs_beta_deg"] == s.max_abs_beta_deg and row["mean_trajectory_error"] == s.mean_trajectory_error


def test_a_task_is_refused_by_a_process_with_other_code_and_the_scheduler_option_beats_the_environment(monkeypatch):
    """cluster._checked: the task runs only where this process's code fingerprint is the client's;
    otherwise CodeMismatch naming both (the worker side of issue 19's code check)."""
    from iesp_tools import cluster
    mine = cluster.worker_code(("none",))
    assert cluster._checked(mine, ("none",), len, [1, 2]) == 2
    with pytest.raises(cluster.CodeMismatch, match=rf"code_sha {mine[:12]}\) differs from the client's \(000000000000\)"):
        cluster._checked("0" * 64, ("none",), len, [1, 2])
    monkeypatch.delenv(cluster.SCHEDULER_ENV, raising=False)
    assert cluster.scheduler_address(None) is None
    monkeypatch.setenv(cluster.SCHEDULER_ENV, "tcp://h:1")
    assert cluster.scheduler_address(None) == "tcp://h:1" and cluster.scheduler_address("tcp://o:2") == "tcp://o:2"
