"""``iesp-campaign report DIR``: report.md with figures from a campaign's results table.

The conclusions of the paper (sections 5-6) are checked one by one by :func:`conclusions`, a plain
function of the result rows (dicts with the columns of ``campaign.COLUMNS``), so that it can be
tested on synthetic rows. Only rows with status ``ok`` count. A claim with no matching runs in the
campaign is ``n/a``. A spin verdict is the speed-gated one (``metrics.Summary.spin``: |beta| > 90 deg
above ``metrics.SPIN_MIN_SPEED``); the heading criterion (``heading_spin``) is shown beside it, and
the runs whose |beta| passed 90 deg only below that speed are listed. Road departures
(``road_departure``: the tyres' outer edge beyond the lane edge) are counted per controller and per
group (trajectory x burst axle).
"""
from __future__ import annotations

import json
import math
import sqlite3
from collections import defaultdict
from pathlib import Path

import yaml

from iesp_common.wheels import WHEEL_NAMES

from iesp_scenario.metrics import SPIN_MIN_SPEED

from .campaign import COLUMNS, CampaignError, export_csv, open_db, read_results

FRONT, REAR = ("FL", "FR"), ("RL", "RR")
AXLES = (("front", FRONT), ("rear", REAR))
CONTROLLERS = ("iesp", "linear", "none")   # the report's order; others after them
HEADLINE = {"trajectory": "bend100", "speed_kmh": 95.0, "burst_wheel": "RR", "mu_burst": 0.05}


def _pairs(rows, pred, a="iesp", b="none"):
    """(row with controller a, row with controller b) of the same parameters otherwise: every axis of
    the campaign but the controller, the dotted path axes (``burst.deflation_duration``, ``road.mu``)
    included (without them, a campaign varying one paired runs of different deflations)."""
    key = lambda r: (r["trajectory"], r["speed_kmh"], r["burst_wheel"], r["mu_burst"], r["max_engine_torque"], r["seed"],
                     r.get("burst_time"), tuple(sorted((k, str(v)) for k, v in r.items() if "." in k)))
    other = {key(r): r for r in rows if r["controller"] == b and pred(r)}
    return [(r, other[key(r)]) for r in rows if r["controller"] == a and pred(r) and key(r) in other]


def _check(claim, paper, ok, measured, n):
    return {"claim": claim, "paper": paper, "verdict": "n/a" if n == 0 else ("PASS" if ok else "FAIL"),
            "measured": measured if n else "no such runs in this campaign"}


def conclusions(rows: list[dict]) -> list[dict]:
    rows = [r for r in rows if r["status"] == "ok"]
    out = []
    front_iesp = [r for r in rows if r["burst_wheel"] in FRONT and r["controller"] == "iesp"]
    front_none = [r for r in rows if r["burst_wheel"] in FRONT and r["controller"] == "none"]
    spins = [r for r in front_iesp if r["spin"]]
    out.append(_check("front burst: IESP avoids the spin", "no spin", not spins,
                      f"{len(spins)}/{len(front_iesp)} front-burst runs spin with IESP "
                      f"(without: {_count(front_none, 'spin')}/{len(front_none)}); {_heading(front_iesp)}"
                      + (f"; e.g. {_onset(spins[0])}" if spins else ""), len(front_iesp)))
    for only_big, label in ((False, "every matched pair"), (True, "pairs where the no-IESP error exceeds 1 m")):
        pairs = _pairs(rows, lambda r: r["burst_wheel"] in FRONT)
        if only_big:
            pairs = [(a, b) for a, b in pairs if b["max_trajectory_error"] > 1.0]
        ratios = sorted(a["max_trajectory_error"] / b["max_trajectory_error"] if b["max_trajectory_error"] > 0 else math.inf
                        for a, b in pairs)
        halved = sum(1 for x in ratios if x <= 0.5)
        worst = max(pairs, key=lambda p: p[0]["max_trajectory_error"] / max(p[1]["max_trajectory_error"], 1e-12), default=None)
        out.append(_check(f"front burst: IESP at least halves the max trajectory error ({label})", "halved",
                          bool(ratios) and halved == len(ratios),
                          f"halved in {halved}/{len(ratios)} pairs; ratio IESP/none median "
                          f"{ratios[len(ratios) // 2]:.2f}, worst {ratios[-1]:.2f} "
                          f"({worst[0]['name']}: {worst[0]['max_trajectory_error']:.2f} m vs "
                          f"{worst[1]['max_trajectory_error']:.2f} m)" if ratios else "", len(ratios)))
    rear = [r for r in rows if r["burst_wheel"] in REAR and r["controller"] == "iesp"]
    rs = [r for r in rear if r["spin"]]
    out.append(_check("rear burst: IESP avoids the spin", "no spin", not rs,
                      f"{len(rs)}/{len(rear)} rear-burst runs spin with IESP; {_heading(rear)}"
                      + (f"; e.g. {_onset(rs[0])}" if rs else ""), len(rear)))
    st = [r for r in rear if r["trajectory"] == "straight" and r["speed_kmh"] < 250.0]
    over = sorted((r for r in st if r["max_trajectory_error"] > 1.0), key=lambda r: -r["max_trajectory_error"])
    worst = max(st, key=lambda r: r["max_trajectory_error"], default=None)
    out.append(_check("rear burst, straight road below 250 km/h: IESP keeps the trajectory error within 1 m",
                      "<= 1 m", not over,
                      f"{len(st) - len(over)}/{len(st)} runs within 1 m; worst {worst['max_trajectory_error']:.2f} m "
                      f"({worst['name']})" if worst else "", len(st)))

    def head(ctrl):
        return [r for r in rows if r["controller"] == ctrl and all(r[k] == v for k, v in HEADLINE.items())]
    hi, hn = head("iesp"), head("none")
    if hi:
        b = max(r["max_abs_beta_deg"] for r in hi)
        e = max(r["max_trajectory_error"] for r in hi)
        out.append(_check("headline case (100 m bend, 95 km/h, RR, mu 0.05), IESP: max |beta| < 2.5 deg", "< 2.5 deg",
                          b < 2.5, f"{b:.2f} deg", 1))
        out.append(_check("headline case, IESP: max trajectory error < 0.8 m", "0.8 m", e < 0.8, f"{e:.2f} m", 1))
    else:
        out.append(_check("headline case (100 m bend, 95 km/h, RR, mu 0.05), IESP", "beta < 2.5 deg, error 0.8 m",
                          False, "", 0))
    out.append(_check("headline case, without IESP: the car spins", "spins (beta to about 700 deg)",
                      all(r["spin"] for r in hn),
                      ", ".join(f"{_onset(r) if r['spin'] else 'no spin'} (max |beta| {r['max_abs_beta_deg']:.0f} deg)"
                                for r in hn), len(hn)))
    return out


def _count(rows, key) -> int:
    """How many rows have verdict ``key`` (a result without the column counts none)."""
    return sum(1 for r in rows if r.get(key))


def _heading(rows) -> str:
    return f"heading criterion: {_count(rows, 'heading_spin')}/{len(rows)}"


def _onset(r) -> str:
    """A spinning run's name with the time and speed of its onset."""
    t, v = r.get("spin_time"), r.get("spin_speed")
    return r["name"] + (f" at {t:.1f} s" if t is not None else "") + (f", {v * 3.6:.0f} km/h" if v is not None else "")


def gated_out(rows) -> list[dict]:
    """The runs whose |beta| passed 90 deg but never above SPIN_MIN_SPEED: spins before the speed
    gate (every |beta| > 90 deg counted), not spins now."""
    return [r for r in rows if r["status"] == "ok" and r["max_abs_beta_deg"] > 90.0 and not r["spin"]]


def _groups(rows):
    """(label, predicate) of the report's groups: trajectory x burst axle, then no burst."""
    out = [(f"{t} {axle}", lambda r, t=t, w=wheels: r["trajectory"] == t and r["burst_wheel"] in w)
           for t in _trajs(rows) for axle, wheels in AXLES]
    out.append(("no burst", lambda r: r["burst_wheel"] not in WHEEL_NAMES))
    return [(label, pred) for label, pred in out if any(pred(r) for r in rows)]


def _ctrls(rows):
    return sorted({r["controller"] for r in rows},
                  key=lambda c: (CONTROLLERS.index(c) if c in CONTROLLERS else len(CONTROLLERS), c))


def verdict_table(rows) -> str:
    """Per group (rows) and controller (columns): beta spins / heading spins / road departures of the runs."""
    ctrls = _ctrls(rows)
    lines = []
    for label, pred in _groups(rows):
        cells = []
        for c in ctrls:
            sel = [r for r in rows if r["controller"] == c and pred(r)]
            cells.append(f"{_count(sel, 'spin')} / {_count(sel, 'heading_spin')} / "
                         f"{_count(sel, 'road_departure')} of {len(sel)}" if sel else "")
        lines.append((label, *cells))
    return _table(("group", *ctrls), lines)


def _value_text(v) -> str:
    """An axis value for a table: a number with %g, a mapping in YAML's flow style (as written)."""
    return f"{v:g}" if isinstance(v, float) else yaml.safe_dump(v, default_flow_style=True, sort_keys=False,
                                                                width=1000).strip().removesuffix("...").strip()


def axis_tables(rows) -> list[str]:
    """Per dotted-path axis of more than one value (``road.mu``, ``burst.deflation_duration``, a
    whole event ``events.0``: the fault campaign's faults): per value (rows) and controller
    (columns), the beta spins / heading spins / road departures of its runs, the median max error,
    and how many runs raised a flag (``flags`` > 0). Markdown lines, empty without such an axis."""
    axes = list(dict.fromkeys(k for r in rows for k in r if k not in COLUMNS))
    ctrls = _ctrls(rows)
    out = []
    for axis in axes:
        values = list(dict.fromkeys(json.dumps(r[axis], sort_keys=False) for r in rows if axis in r))
        if len(values) < 2:
            continue
        lines = []
        for v in values:
            cells = []
            for c in ctrls:
                sel = [r for r in rows if r["controller"] == c and axis in r and json.dumps(r[axis]) == v]
                med = sorted(r["max_trajectory_error"] for r in sel)[len(sel) // 2] if sel else None
                cells.append(f"{_count(sel, 'spin')} / {_count(sel, 'heading_spin')} / {_count(sel, 'road_departure')} "
                             f"of {len(sel)}, {med:.2f} m, flagged {sum(1 for r in sel if r.get('flags'))}"
                             if sel else "")
            lines.append((f"`{_value_text(json.loads(v))}`", *cells))
        out += [f"### `{axis}`", "",
                "Per value: beta spins / heading spins / road departures of its runs, their median max trajectory "
                "error, and how many raised a flag (invalid input, dropped message, fail-safe, lost node, alarm).", "",
                _table((axis, *ctrls), lines), ""]
    return out


# ------------------------------------------------------------------------------------ figures

def _grid(rows, metric, ctrl, traj, mus):
    """Worst case (max over speeds, torques, seeds) of a metric per wheel (rows) x mu_burst (cols)."""
    import numpy as np
    g = np.full((len(WHEEL_NAMES), len(mus)), np.nan)
    for r in rows:
        if r["controller"] == ctrl and r["trajectory"] == traj and r["burst_wheel"] in WHEEL_NAMES:
            i, j = WHEEL_NAMES.index(r["burst_wheel"]), mus.index(r["mu_burst"])
            v = float(r[metric])
            g[i, j] = v if math.isnan(g[i, j]) else max(g[i, j], v)
    return g


def _trajs(rows):
    order = ("straight", "bend100", "bend50", "none")
    return sorted({r["trajectory"] for r in rows}, key=lambda t: order.index(t) if t in order else 9)


def heatmaps(rows, metric, label, path, log=False):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm
    import numpy as np
    ctrls = _ctrls(rows)
    trajs = _trajs(rows)
    mus = sorted({r["mu_burst"] for r in rows if r["mu_burst"] is not None}, reverse=True)
    grids = {(c, t): _grid(rows, metric, c, t, mus) for c in ctrls for t in trajs}
    vals = np.concatenate([g[np.isfinite(g)] for g in grids.values()] or [np.array([1.0])])
    lo, hi = max(float(vals.min()), 1e-2), max(float(vals.max()), 1e-1)
    norm = LogNorm(lo, hi) if log else None
    fig, axes = plt.subplots(len(ctrls), len(trajs), figsize=(3.8 * len(trajs) + 1.2, 2.9 * len(ctrls) + 0.6),
                             squeeze=False, layout="constrained")
    for i, c in enumerate(ctrls):
        for j, t in enumerate(trajs):
            ax, g = axes[i][j], grids[(c, t)]
            im = ax.imshow(np.clip(g, lo, None) if log else g, cmap="viridis", norm=norm,
                           vmin=None if log else 0, vmax=None if log else hi, aspect="auto")
            for (a, b), v in np.ndenumerate(g):
                if np.isfinite(v):
                    ax.text(b, a, f"{v:.0f}" if v >= 100 else f"{v:.3g}", ha="center", va="center", fontsize=7,
                            color="white" if (norm(v) if log else v / hi) < 0.5 else "black")
            ax.set_xticks(range(len(mus)), [f"{m:g}" for m in mus], fontsize=8)
            ax.set_yticks(range(len(WHEEL_NAMES)), WHEEL_NAMES, fontsize=8)
            ax.set_title(f"{t}, {c}", fontsize=9)
            if i == len(ctrls) - 1:
                ax.set_xlabel("mu_burst")
    fig.colorbar(im, ax=axes, shrink=0.6, label=label)
    fig.suptitle(f"{label}: worst case over speeds, per burst wheel and mu_burst")
    fig.savefig(path, dpi=90)
    plt.close(fig)


def rate_bars(rows, key, title, path):
    """Share of the runs with verdict ``key`` (spin, heading_spin, road_departure) per burst wheel,
    one panel per trajectory, one bar per controller."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ctrls = _ctrls(rows)
    trajs = _trajs(rows)
    fig, axes = plt.subplots(1, len(trajs), figsize=(4 * len(trajs), 3.2), squeeze=False, sharey=True)
    w = 0.8 / max(len(ctrls), 1)
    for j, t in enumerate(trajs):
        ax = axes[0][j]
        for k, c in enumerate(ctrls):
            rates = []
            for wh in WHEEL_NAMES:
                sel = [r for r in rows if r["trajectory"] == t and r["controller"] == c and r["burst_wheel"] == wh]
                rates.append(100.0 * _count(sel, key) / len(sel) if sel else 0.0)
            ax.bar([x + k * w for x in range(len(WHEEL_NAMES))], rates, w, label=c)
        ax.set_xticks([x + w * (len(ctrls) - 1) / 2 for x in range(len(WHEEL_NAMES))], WHEEL_NAMES)
        ax.set_title(t)
        ax.set_ylim(0, 105)
    axes[0][0].set_ylabel("runs [%]")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle(f"{title} per burst wheel, over mu_burst and speeds", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def straight_rear_error(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for c in sorted({r["controller"] for r in rows}):
        pts = defaultdict(float)
        for r in rows:
            if r["trajectory"] == "straight" and r["burst_wheel"] in REAR and r["controller"] == c:
                pts[r["speed_kmh"]] = max(pts[r["speed_kmh"]], r["max_trajectory_error"])
        if pts:
            xs = sorted(pts)
            ax.plot(xs, [pts[x] for x in xs], "o-", label=c)
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="paper: 1 m")
    ax.set_yscale("log")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("max trajectory error [m]")
    ax.set_title("straight road, rear burst: worst case over wheel and mu_burst", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ------------------------------------------------------------------------------------ report

def _shown(path: str) -> str:
    """A path as the report shows it: relative to the working directory when it lies under it."""
    p = Path(path)
    return str(p.relative_to(Path.cwd())) if p.is_absolute() and p.is_relative_to(Path.cwd()) else path


def _table(header, lines):
    esc = lambda x: str(x).replace("|", "\\|")
    return "\n".join(["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                     + ["| " + " | ".join(esc(x) for x in line) + " |" for line in lines])


def write_report(campaign_dir) -> Path:
    d = Path(campaign_dir)
    if not (d / "results.sqlite").is_file():
        raise CampaignError(f"{d}: no results.sqlite here (not a campaign directory, or nothing has run yet)")
    try:
        db = open_db(d / "results.sqlite")
        rows = read_results(db)
        export_csv(db, d / "results.csv")
        db.close()
    except sqlite3.Error as e:
        raise CampaignError(f"{d / 'results.sqlite'}: {e}") from None
    meta = json.loads((d / "campaign.json").read_text()) if (d / "campaign.json").is_file() else {}
    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        raise CampaignError(f"{d}: no finished run in results.sqlite")
    v = f"{SPIN_MIN_SPEED:g} m/s"
    rates = [("spin_rate.png", "spin", f"spin rate (|beta| > 90 deg above {v})"),
             ("heading_spin_rate.png", "heading_spin", f"heading-spin rate (|heading - path| > 90 deg above {v})"),
             ("departure_rate.png", "road_departure", "road-departure rate (tyres beyond the lane edge)")]
    figs = [("max_beta.png", "max |beta| [deg]"), ("max_error.png", "max trajectory error [m]"),
            *[(f, t) for f, _, t in rates], ("straight_rear_error.png", "rear burst on the straight")]
    heatmaps(ok, "max_abs_beta_deg", "max |beta| [deg]", d / figs[0][0], log=True)
    heatmaps(ok, "max_trajectory_error", "max trajectory error [m]", d / figs[1][0], log=True)
    for f, key, title in rates:
        rate_bars(ok, key, title, d / f)
    straight_rear_error(ok, d / figs[-1][0])
    checks = conclusions(rows)
    failed = [r for r in rows if r["status"] != "ok"]
    total = meta.get("scenarios", len(rows))
    walls = [r["wall_time"] for r in ok if r["wall_time"]]
    codes = {r.get("code_sha") for r in ok}
    L = [f"# Campaign report: {meta.get('name', d.name)}", "",
         f"{meta.get('description', '')}".strip(), "",
         f"Campaign file `{meta.get('source', '?')}`, base scenario `{_shown(meta.get('base', '?'))}`, mode "
         f"{meta.get('mode', '?')}, code `{'`, `'.join(sorted(str(c)[:12] for c in codes))}` (column `code_sha`: "
         f"sha256 of the packages' sources and calibration files)"
         + (f", git `{meta['git']}`" if meta.get("git") else "") + f". {len(ok)} of {total} scenarios finished, {len(failed)} failed or not finished"
         + (f"; run wall time per scenario median {sorted(walls)[len(walls) // 2]:.1f} s, sum {sum(walls) / 60:.1f} min"
            if walls else "") + ". Results: `results.sqlite` (table `results`), `results.csv`.", "",
         *([f"**Warning: these results come from {len(codes)} versions of the code (column `code_sha`); "
            f"rerun the campaign to bring them to one.**", ""] if len(codes) > 1 else []),
         "## The paper's conclusions, checked", "",
         _table(("claim", "paper", "measured here", "verdict"),
                [(c["claim"], c["paper"], c["measured"], c["verdict"]) for c in checks]), ""]
    diff = [c for c in checks if c["verdict"] == "FAIL"]
    L += ["## Where this project differs from the paper", ""]
    if diff:
        L += [f"- **{c['claim']}**: the paper says {c['paper']}; this project measures {c['measured']}." for c in diff]
    else:
        L.append("Nowhere among the claims checked above" + (" (some could not be checked: n/a)." if any(
            c["verdict"] == "n/a" for c in checks) else "."))
    L += ["", "## Figures", ""] + [f"![{t}]({f})\n" for f, t in figs]
    L += ["## Per controller", "",
          f"spin: |beta| > 90 deg above {v} (SPIN_MIN_SPEED); heading spin: |heading - path tangent| > 90 deg "
          f"above {v}; road departure: |trajectory error| > lane_width / 2 - the car's half width (the tyres' "
          "outer edge beyond the lane edge).", "",
          _table(("controller", "runs", "spin", "heading spin", "road departure", "median spin onset [km/h]",
                  "median max abs(beta) [deg]", "median max error [m]", "worst max error [m]",
                  "worst departure [m]"),
                 [_ctrl_line(ok, c) for c in _ctrls(ok)]), "",
          "## Spins and road departures per group", "",
          "beta spins / heading spins / road departures of the group's runs, per controller.", "",
          verdict_table(ok), ""]
    per_axis = axis_tables(ok)
    if per_axis:
        L += ["## Per value of the campaign's other axes", "", *per_axis]
    low = gated_out(ok)
    L += [f"## Runs whose |beta| passed 90 deg only below {v}", "",
          "Not spins (the speed gate); every |beta| > 90 deg counted before issue 17." if low else
          "None: every run whose |beta| passed 90 deg did so above the speed gate.", ""]
    if low:
        L += [_table(("scenario", "max abs(beta) [deg]", "heading spin", "final speed [km/h]"),
                     [(r["name"], f"{r['max_abs_beta_deg']:.0f}", "yes" if r.get("heading_spin") else "no",
                       f"{r['final_speed'] * 3.6:.1f}") for r in low]), ""]
    if failed:
        L += ["## Runs that did not finish", "",
              _table(("scenario", "status", "exit code", "run dir"),
                     [(r["name"], r["status"], r["exit_code"], r["run_dir"] or "") for r in failed]), ""]
    path = d / "report.md"
    path.write_text("\n".join(L))
    return path


def _ctrl_line(rows, c):
    sel = [r for r in rows if r["controller"] == c]
    med = lambda xs: sorted(xs)[len(xs) // 2]
    onsets = [r["spin_speed"] * 3.6 for r in sel if r["spin"] and r.get("spin_speed") is not None]
    return (c, len(sel), _count(sel, "spin"), _count(sel, "heading_spin"), _count(sel, "road_departure"),
            f"{med(onsets):.0f}" if onsets else "", f"{med([r['max_abs_beta_deg'] for r in sel]):.2f}",
            f"{med([r['max_trajectory_error'] for r in sel]):.2f}", f"{max(r['max_trajectory_error'] for r in sel):.2f}",
            f"{max(r.get('max_departure') or 0.0 for r in sel):.2f}")
