# IESP workspace. `make test` and `make demo` set up whatever is missing first (see scripts/setup.sh).
.PHONY: setup test clean

setup:
	@bash scripts/setup.sh

## make test [PYTEST_ARGS="-k plant -x"]: set up, then run every test
test: setup
	@bash scripts/test.sh $(PYTEST_ARGS)

clean:
	rm -rf build install log
