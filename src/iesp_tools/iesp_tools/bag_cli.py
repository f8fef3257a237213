"""``iesp-bag``: inspect the bags of IESP runs (rosbag2 directories with MCAP storage).

    iesp-bag info BAG [--json]                    topics, types, counts, duration (like ros2 bag info)
    iesp-bag metrics BAG                          the scenario summary recomputed from the ground truth (JSON)
    iesp-bag plot BAG [--out DIR]                 beta / psi_dot, trajectory error, path, brakes (PNG)
    iesp-bag compare BAG BAG... [--out DIR]       the summaries side by side, and the figures on the same axes
    iesp-bag export BAG --topic T --fields a,b    CSV of chosen fields (to stdout or --out FILE)
    iesp-bag recover BAG NEW                      rewrite an incomplete bag (recorder killed) into a complete one

A bag that was not closed (recorder killed, file truncated) is refused with what is readable;
``--partial`` reads its complete chunks. Errors name the file and what is wrong; exit codes: 0 ok,
2 bad bag or arguments, 1 anything else.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .bag import FIGURES, BagError, analyse, export_csv, format_info, info, open_bag, plot, recover, summary_record


def _parser():
    ap = argparse.ArgumentParser(prog="iesp-bag", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("\n\n", 1)[1])
    sub = ap.add_subparsers(dest="command", required=True)

    def add(name, help_, bags="one"):
        p = sub.add_parser(name, help=help_)
        if bags == "one":
            p.add_argument("bag", type=Path, help="bag directory (or .mcap file)")
        else:
            p.add_argument("bags", type=Path, nargs="+", help="bag directories (or .mcap files)")
        p.add_argument("--partial", action="store_true", help="read an incomplete bag up to its last complete chunk")
        return p

    p = add("info", "topics, types, counts, duration")
    p.add_argument("--json", action="store_true", help="as JSON")
    add("metrics", "scenario summary from the bag's ground truth (JSON)")
    p = add("plot", "PNG figures of one run (paper Fig. 13-15, path, brakes)")
    p.add_argument("--out", type=Path, default=None, help="directory for the PNGs (default: <bag>/../plots)")
    p = add("compare", "the summaries side by side and the figures of several runs on the same axes", bags="many")
    p.add_argument("--out", type=Path, required=True, help="directory for the PNGs")
    p.add_argument("--labels", default=None, help="comma-separated legend labels, one per bag")
    p = add("export", "CSV of chosen fields of one topic")
    p.add_argument("--topic", required=True, help="e.g. /vehicle/ground_truth")
    p.add_argument("--fields", required=True, help="comma-separated fields, e.g. beta,yaw_rate,pose.position.x,brake_torque[3]")
    p.add_argument("--out", type=Path, default=None, help="CSV file (default: stdout)")
    p = sub.add_parser("recover", help="rewrite an incomplete bag into a new complete bag")
    p.add_argument("bag", type=Path)
    p.add_argument("new", type=Path, help="the bag directory to create")
    return ap


def run(args) -> int:
    if args.command == "recover":
        bag = recover(args.bag, args.new)
        print(f"recovered {sum(bag.counts.values())} messages into {args.new}")
        print(format_info(info(bag)))
        return 0
    if args.command == "compare":
        labels = args.labels.split(",") if args.labels else [None] * len(args.bags)
        if len(labels) != len(args.bags):
            raise BagError(f"--labels has {len(labels)} labels for {len(args.bags)} bags")
        runs = [analyse(open_bag(b, args.partial), label) for b, label in zip(args.bags, labels)]
        from .run import comparison
        print(comparison([{**summary_record(r), "scenario": r.label,
                           "controller": r.scenario.controller if r.scenario is not None else "-"} for r in runs]))
        for f in plot(runs, args.out, prefix="compare_"):
            print(f)
        return 0
    bag = open_bag(args.bag, args.partial)
    if args.command == "info":
        d = info(bag)
        print(json.dumps(d, indent=2) if args.json else format_info(d))
    elif args.command == "metrics":
        print(json.dumps(summary_record(analyse(bag)), indent=2))
    elif args.command == "plot":
        out = args.out or (Path(bag.path).resolve().parent / "plots")
        for f in plot([analyse(bag)], out):
            print(f)
    elif args.command == "export":
        fields = [f.strip() for f in args.fields.split(",") if f.strip()]
        if not fields:
            raise BagError(f"--fields {args.fields!r}: no field given")
        if args.out:
            with open(args.out, "w", newline="") as f:
                n = export_csv(bag, args.topic, fields, f)
            print(f"{n} rows to {args.out}", file=sys.stderr)
        else:
            export_csv(bag, args.topic, fields, sys.stdout)
    return 0


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        return run(args)
    except BagError as e:
        print(f"iesp-bag: error: {e}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except Exception as e:   # noqa: BLE001 - never a traceback for a user's file
        where = getattr(args, "bag", None) or getattr(args, "bags", None)
        print(f"iesp-bag: error: {where}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

__all__ = ["main", "FIGURES"]
