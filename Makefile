# Two commands do everything: `make demo` and `make test` (both run the idempotent set-up first).
PY := .venv/bin/python
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1

.PHONY: setup demo test lint bench clean
setup:
	@bash tools/setup.sh

demo: setup
	$(PY) -m verification.case1 --out results/case1

test: setup
	$(PY) -m pytest -q tests

lint: setup
	.venv/bin/ruff check formulation meshes verification tests

bench: setup
	$(PY) -m verification.bench_case1

clean:
	rm -rf results .pytest_cache
