"""Generate the paper's section-5 test matrix as scenario files.

The matrix has one definition: the campaign file `campaigns/paper.yaml` (4 burst wheels x mu_burst
0.8, 0.6, 0.4, 0.2, 0.05 x straight road with stop aside / 100 m / 50 m right bend x speeds x iesp,
linear, none; see campaigns/README.md). This writes its expansion, every scenario validated, as
OUT_DIR/scenarios/<name>.yaml, each runnable alone:

    python scenarios/generate_matrix.py OUT_DIR [--campaign campaigns/paper.yaml]
    scripts/run_scenario.sh OUT_DIR/scenarios/bend100_95kmh_rr_mu0.05_iesp.yaml
"""
import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
try:
    from iesp_tools.campaign import CampaignError, load_campaign, write_scenarios
except ImportError:  # run from a checkout without scripts/env.sh: use the sources
    for pkg in ("iesp_vehicle_sim", "iesp_common", "iesp_autopilot"):
        sys.path.insert(0, str(ROOT / "src" / pkg))
    from iesp_tools.campaign import CampaignError, load_campaign, write_scenarios

PAPER = ROOT / "campaigns" / "paper.yaml"


def generate(out_dir, campaign=PAPER) -> list:
    """Write the campaign's scenarios to ``out_dir``/scenarios; their paths."""
    _, items = load_campaign(campaign)
    write_scenarios(items, Path(out_dir))
    return [it.path for it in items]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--campaign", type=Path, default=PAPER, help="campaign file (default campaigns/paper.yaml)")
    args = ap.parse_args(argv)
    try:
        files = generate(args.out_dir, args.campaign)
    except CampaignError as e:
        print(f"generate_matrix: {e}", file=sys.stderr)
        return 2
    print(f"{len(files)} scenarios in {args.out_dir / 'scenarios'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
