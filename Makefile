# IESP workspace. `make test` and `make demo` set up whatever is missing first (see scripts/setup.sh).
.PHONY: setup test lint demo bench paper-results clean

setup:
	@bash scripts/setup.sh

## make test [PYTEST_ARGS="-k plant -x"]: set up, then run every test
test: setup
	@bash scripts/test.sh $(PYTEST_ARGS)

## make lint: set up, then ruff check the whole tree (rules in ruff.toml)
lint: setup
	@bash -c 'source scripts/env.sh && ruff check .'

clean:
	rm -rf build install log

## make demo: set up, then run the paper's example (100 m right bend, 95 km/h, rear-right burst at
## 6 s, mu_burst 0.05) through the node graph with the IESP off and on, and compare them
demo: setup
	@bash scripts/run_scenario.sh --quiet --compare-plot scenarios/paper_bend100_rr_burst_none.yaml scenarios/paper_bend100_rr_burst_iesp.yaml

## make bench: set up, then run every benchmark of bench/ and write bench/results.md
bench: setup
	@bash -c 'source scripts/env.sh && python bench/run_all.py'

## make paper-results [WORKERS=2]: set up, then regenerate campaigns/results/paper/ (the paper campaign
## in-process, its report, compared with the kept results first): scripts/paper-results.sh
paper-results: setup
	@bash scripts/paper-results.sh $(or $(WORKERS),2)
