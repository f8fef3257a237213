#!/usr/bin/env bash
# scripts/paper-results.sh [WORKERS]: regenerate the kept paper results (campaigns/results/paper/)
# in one command: the paper campaign in-process into a fresh temporary directory (WORKERS, default
# 2), its report, the comparison with the kept results (--rtol 1e-6: printed, for the commit
# message; a difference does not stop the update), then the report, results.csv and the figures
# copied over the kept ones. The campaign directory is left in place (its path is printed).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
# shellcheck source=/dev/null
source scripts/env.sh
workers="${1:-2}"
kept=campaigns/results/paper
out="$(mktemp -d "${TMPDIR:-/tmp}/paper-results.XXXXXX")/paper"
python -m iesp_tools.campaign run campaigns/paper.yaml --mode inprocess --workers "$workers" --out "$out"
python -m iesp_tools.campaign report "$out"
echo "--- against the kept results ($kept):"
python -m iesp_tools.campaign compare "$kept" "$out" --rtol 1e-6 || echo "(the kept results differ: see above)"
rm -f "$kept"/*.png
cp "$out/report.md" "$out/results.csv" "$out"/*.png "$kept/"
echo "updated $kept from $out (git diff --stat -- $kept)"
