"""Estimation vs control: a campaign run with the true states (``iesp-campaign run --truth``)
against the same campaign run with the controllers' estimates.

    iesp-campaign truth-report TRUTH_DIR ESTIMATES_DIR [--out FILE]

For every run that spins (the spin verdict of the results table) with its estimates, the same
scenario with the true slip angle, speed and burst wheel tells which it is: held with the truth
-> an **estimation** failure; spins with the truth too -> a **control** failure (the law, or the
physics). A point (a scenario without its controller) that no stability controller holds even with
the true states is checked against its friction budget (``iesp_scenario.budget``): the lateral
demand of the path at the burst speed against the grip of the remaining tyres, in total and per
axle. Writes a Markdown report (default ``TRUTH_DIR/truth_report.md``).
"""
from __future__ import annotations

import math
from pathlib import Path

from .campaign import CampaignError, finished_runs


def _point(row) -> str:
    """A run's name without its controller: the scenario the controllers are compared on."""
    return row["name"].replace(f"_{row['controller']}", "", 1)


def classify(estimates: dict, truth: dict) -> dict:
    """Per run name in both: 'held' (no spin either way), 'estimation' (spins with its estimates,
    held with the truth), 'control' (spins with both), 'truth_spin' (held with its estimates,
    spins with the truth)."""
    out = {}
    for n in sorted(estimates.keys() & truth.keys()):
        e, t = bool(estimates[n]["spin"]), bool(truth[n]["spin"])
        out[n] = "control" if e and t else "estimation" if e else "truth_spin" if t else "held"
    return out


def lost_points(truth: dict, controllers=("iesp", "linear")) -> list[str]:
    """The points (scenarios without the controller) at which every one of ``controllers`` present
    spins even with the true states."""
    by: dict = {}
    for r in truth.values():
        if r["controller"] in controllers:
            by.setdefault(_point(r), []).append(bool(r["spin"]))
    return sorted(p for p, spins in by.items() if len(spins) == len(controllers) and all(spins))


def _budget_rows(truth_dir: Path, truth: dict, points: list[str]):
    """(point, Budget, holdable speed) of each point, from its scenario file in ``truth_dir``."""
    from iesp_scenario.budget import friction_budget, holdable_speed
    from iesp_scenario.scenario import load_scenario
    rows = []
    for p in points:
        r = next(r for r in truth.values() if _point(r) == p)
        sc = load_scenario(truth_dir / "scenarios" / f"{r['name']}.yaml")
        rows.append((p, friction_budget(sc), holdable_speed(sc)))
    return rows


def _over_budget(truth_dir: Path, truth: dict) -> list[str]:
    """The section on every burst point over its friction budget at the burst speed (any ratio > 1),
    held or not with the true states: how far the budget explains the losses."""
    points = sorted({_point(r) for r in truth.values() if r["controller"] in ("iesp", "linear")
                     and r["burst_wheel"] not in (None, "none")})
    spin = {(_point(r), r["controller"]): bool(r["spin"]) for r in truth.values()}
    rows = [(p, b, v) for p, b, v in _budget_rows(truth_dir, truth, points)
            if max(b.ratio, b.ratio_front, b.ratio_rear) > 1.0]
    rows.sort(key=lambda x: x[1].speed - x[2])
    verdict = lambda p, c: "-" if (p, c) not in spin else "spin" if spin[p, c] else "held"
    lines = ["", f"## Every point over its friction budget at the burst speed: {len(rows)}", "",
             "Any ratio above 1 (total, front or rear axle), with the verdicts of the IESP and the linear ESC given "
             "the true states; sorted by the speed to shed (burst speed - holdable speed). A controller holds such "
             "a point only by slowing the car down while the tyre deflates.", "",
             "| point | ratio | front ratio | rear ratio | holdable V (km/h) | to shed (km/h) | iesp | linear |",
             "|---|---|---|---|---|---|---|---|"]
    lines += [f"| `{p}` | {_f(b.ratio)} | {_f(b.ratio_front)} | {_f(b.ratio_rear)} | {_speed(v)} | "
              f"{(b.speed - v) * 3.6:.1f} | {verdict(p, 'iesp')} | {verdict(p, 'linear')} |" for p, b, v in rows]
    return lines


def _speed(v) -> str:
    from iesp_scenario.budget import MAX_SPEED
    return f"> {MAX_SPEED * 3.6:.0f}" if v >= MAX_SPEED else f"{v * 3.6:.0f}"


def _f(x, d=2):
    return "inf" if math.isinf(x) else f"{x:.{d}f}"


def write_truth_report(truth_dir, estimates_dir, out=None) -> Path:
    """The Markdown report (module doc); its path."""
    truth_dir, estimates_dir = Path(truth_dir), Path(estimates_dir)
    truth, est = finished_runs(truth_dir), finished_runs(estimates_dir)
    modes = {r.get("mode") for r in truth.values()}
    if modes != {"inprocess-truth"}:
        raise CampaignError(f"{truth_dir}: its runs are of mode {', '.join(sorted(map(str, modes)))}, not "
                            f"inprocess-truth (run the campaign with --mode inprocess --truth)")
    cls = classify(est, truth)
    if not cls:
        raise CampaignError(f"{truth_dir} and {estimates_dir}: no run finished in both")
    ctrls = sorted({truth[n]["controller"] for n in cls})
    lines = [f"# Estimation vs control: `{truth_dir}` (true states) against `{estimates_dir}` (estimates)", "",
             f"{len(cls)} runs finished in both. A spin with the estimates that the true slip angle, speed and "
             "burst wheel avoid is an **estimation** failure; one that spins with the truth as well is a "
             "**control** failure (the law, or the physics: see the friction budget below).", "",
             "| controller | runs | spins with estimates | spins with truth | estimation | control | "
             "held with estimates, spin with truth |", "|---|---|---|---|---|---|---|"]
    for c in ctrls:
        kinds = [k for n, k in cls.items() if truth[n]["controller"] == c]
        n = {k: kinds.count(k) for k in ("estimation", "control", "truth_spin")}
        lines.append(f"| {c} | {len(kinds)} | {n['estimation'] + n['control']} | {n['control'] + n['truth_spin']} | "
                     f"{n['estimation']} | {n['control']} | {n['truth_spin']} |")
    for kind, title in (("estimation", "Estimation failures (held with the true states)"),
                        ("control", "Control failures (spin with the true states too)"),
                        ("truth_spin", "Held with the estimates, spin with the true states")):
        names = [n for n, k in cls.items() if k == kind]
        if names:
            lines += ["", f"## {title}: {len(names)}", ""]
            lines += [f"- `{n}`: max |beta| {est[n]['max_abs_beta_deg']:.1f} deg with estimates, "
                      f"{truth[n]['max_abs_beta_deg']:.1f} deg with truth" for n in names]
    points = lost_points(truth)
    lines += ["", f"## Lost even with the true states: {len(points)} points where neither the IESP nor the "
              "linear ESC holds", ""]
    if points:
        lines += ["The friction budget (`iesp_scenario.budget.friction_budget`): the path's lateral demand "
                  "m V^2 |kappa| at the burst speed (the tightest curvature: the arc, or the stop aside's peak "
                  "8 d / L^2 on the straight) against sum mu_i Fz_i of the steady loads with the burst tyre "
                  "fully deflated on mu_burst; per axle the demand is its share (l_r / l front, l_f / l rear). "
                  "A ratio above 1: that grip cannot hold the path at that speed; holdable V: the highest speed "
                  "at which every ratio is within 1 (`holdable_speed`).", "",
                  "| point | V (km/h) | a_y (g) | demand (kN) | grip (kN) | ratio | rear demand / grip (kN) | "
                  "rear ratio | front ratio | holdable V (km/h) |", "|---|---|---|---|---|---|---|---|---|---|"]
        for p, b, v_ok in _budget_rows(truth_dir, truth, points):
            lines.append(f"| `{p}` | {b.speed * 3.6:.0f} | {b.lateral_acceleration / 9.80665:.3f} | "
                         f"{b.demand / 1e3:.2f} | {b.grip / 1e3:.2f} | {_f(b.ratio)} | "
                         f"{b.demand_rear / 1e3:.2f} / {b.grip_rear / 1e3:.2f} | {_f(b.ratio_rear)} | "
                         f"{_f(b.ratio_front)} | {_speed(v_ok)} |")
    lines += _over_budget(truth_dir, truth)
    path = Path(out) if out is not None else truth_dir / "truth_report.md"
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)
    return path
