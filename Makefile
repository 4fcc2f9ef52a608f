# Two commands do everything: `make demo` (paper case 1 on the FEniCSx product, cross-checked against the
# direct reference) and `make test` (both run the idempotent set-up first).
PY := .venv/bin/python
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
# one thread per process: MUMPS/OpenBLAS threads oversubscribe the 2 cores (7.7 s -> 1.3 s of
# linear solves on case 3b with dolfinx 0.9), and MPI ranks are the parallelism
export OMP_NUM_THREADS := 1
export OPENBLAS_NUM_THREADS := 1

.PHONY: setup demo test lint bench verify clean
setup:
	@bash tools/setup.sh

demo: setup
	$(PY) -m verification.demo --out results/demo

test: setup
	$(PY) -m verification --quick --out results/verification-quick
	$(PY) -m pytest -q tests

lint: setup
	.venv/bin/ruff check formulation meshes verification tests

bench: setup
	$(PY) -m verification.bench.case1
	$(PY) -m verification.bench.kernels

verify: setup
	$(PY) -m verification --out reports

clean:
	rm -rf results .pytest_cache
