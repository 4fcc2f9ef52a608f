# Two commands do everything: `make demo` (paper case 1 on the FEniCSx product, cross-checked against the
# direct reference) and `make test` (both run the idempotent set-up first).
PY := .venv/bin/python
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
# one thread per process: MUMPS/OpenBLAS threads oversubscribe the 2 cores (7.7 s -> 1.3 s of
# linear solves on case 3b with dolfinx 0.9), and MPI ranks are the parallelism
export OMP_NUM_THREADS := 1
export OPENBLAS_NUM_THREADS := 1

.PHONY: setup demo test lint bench verify mutations paraview clean
setup:
	@bash tools/setup.sh

demo: setup
	$(PY) -m verification.demo --out results/demo

test: setup
	$(PY) -m verification --quick --out results/verification-quick
	$(PY) -m pytest -q tests

lint: setup
	.venv/bin/ruff check formulation meshes verification tests

# Every benchmark prints its figures (under a minute in all). case1 runs in full (seconds), the
# others in their --quick sizes, since their full runs take minutes to hours (kernels ~2 min,
# compile ~1 min, compare_backends a few minutes, assembly to 100 000 elements ~10 min,
# exudyn_peer ~8 min, static_solve ~1.5 h, orderings ~10 min): for those, run `$(PY) -m verification.bench.NAME`.
bench: setup
	$(PY) -m verification.bench.case1
	$(PY) -m verification.bench.kernels --quick
	$(PY) -m verification.bench.assembly --quick
	$(PY) -m verification.bench.compile --quick
	$(PY) -m verification.bench.compare_backends --quick
	$(PY) -m verification.bench.static_solve --quick
	$(PY) -m verification.bench.orderings --quick
	$(PY) -m verification.bench.exudyn_peer --quick
	$(PY) -m verification.bench.sweep --quick

verify: setup
	$(PY) -m verification --out reports

# The mutation check (about 20 minutes): each deliberate bug of verification/mutations.py in a temporary
# copy of the tree, one at a time, against the fast tests with Exudyn hidden; prints the score and the
# survivors, writes reports/mutations.md.  Run it after any change to a physics part.
mutations: setup
	$(PY) -m verification.mutations

# The field files in ParaView's own readers (opt-in: needs Debian's paraview, python3-paraview, xvfb)
paraview: setup
	ANCF_PARAVIEW=1 $(PY) -m pytest -q tests/formulation/test_paraview.py

clean:
	rm -rf results .pytest_cache
