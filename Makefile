# `make demo` and `make test` each create or reuse .venv, install what they need, and run.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.omega-rm-installed

.PHONY: install demo test test-fast lint typecheck bench mutation results clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	# The CPU build of torch lies on this machine's disk; install it before anything
	# can pull a CUDA build in as a dependency.
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(PY) examples/demo.py

test: $(STAMP)
	@command -v dot >/dev/null || echo "note: Graphviz's dot is missing, so the tests that draw SVG files are skipped (apt-get install graphviz)"
	$(PY) -m pytest
	$(MAKE) lint typecheck

# the edit-test loop: everything but the tests marked slow (training, subprocesses,
# sweeps, heavy property tests), with 3/10 of each property test's examples; `make
# test` runs them all, in full
test-fast: $(STAMP)
	HYPOTHESIS_PROFILE=fast $(PY) -m pytest -m "not slow"

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

typecheck: $(STAMP)
	$(VENV)/bin/mypy --strict automata rewardmachines gantry rl

bench: $(STAMP)
	$(PY) benchmarks/bench_automata.py
	$(PY) benchmarks/bench_emptiness.py
	$(PY) benchmarks/bench_checks.py
	$(PY) benchmarks/bench_help.py
	$(PY) benchmarks/bench_gantry.py
	$(PY) benchmarks/bench_train_step.py

# Mutation testing of the formal core (not in CI): mutants of the files [tool.mutmut]
# lists in pyproject.toml against the core's tests, with the property tests at 3/10 of
# their examples (the `mutation` profile, tests/examples.py). About 6,000 mutants: 69
# minutes on 2 cores for a whole run; a rerun checks only what is unchecked or changed,
# so a stopped run goes on where it stopped (`make clean` starts afresh).
mutation: $(STAMP)
	$(PY) -m pip install -q 'mutmut>=3.8,<4'
	HYPOTHESIS_PROFILE=mutation $(VENV)/bin/mutmut run --max-children 2 > mutation.log 2>&1 || true
	$(PY) benchmarks/mutation_report.py --survivors

# Every run behind docs/results.md, one sweep folder each under runs/ (many hours on 2
# cores; rerun to resume), then each sweep's report.
SWEEPS := thesis learn-fast earlier-budgets cells cell-sizes fast-ten-seeds thirty-minutes-ten-seeds \
	any-cell any-cell-approaches thesis-auto-ten-seeds fast-then-slow-more-seeds fast-then-slow-crm \
	fast-then-slow-longer flow-shop-longer three-products-longer flow-line-longer flow-shop-exact-crm \
	thesis-longer flow-shop-shaping load-order any-cell-load-order original-load-order load-order-check
results: $(STAMP)
	for s in $(SWEEPS); do \
	    $(VENV)/bin/gantry-sweep benchmarks/sweeps/$$s.toml --out runs/$$s; \
	    $(VENV)/bin/gantry-sweep --report runs/$$s > /dev/null; \
	done

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache .hypothesis out mutants mutation.log
