# decpomdp-pso: `make run` runs the default experiment, `make test` the test suite.
# Both create the virtual environment in .venv on first use.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp

.PHONY: setup run test bench lint clean figures paper leaderboard tune

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	touch $(STAMP)

setup: $(STAMP)

run: setup
	$(VENV)/bin/decpomdp-pso

test: setup
	$(PY) -m pytest -q

# Each scripts/bench_<topic>.py prints its table and writes timings/<topic>.md.
bench: setup
	@set -e; for script in scripts/bench_*.py; do $(PY) $$script; done

# Figures and summary tables into <dir>/figures/ for each RUN directory (run or
# multirun); without RUN, the newest results under outputs/ (`make run` then
# `make figures` draws that run).
RUN ?=
figures: setup
	$(PY) scripts/make_figures.py $(RUN)

# The paper's study (PSO vs random search, 100 + 100 trials per problem, default
# budgets) into outputs/paper/<stamp>/, then figures + report into reports/paper/.
PAPER_PROBLEMS ?= tiger navigation
paper: setup
	$(PY) scripts/make_paper.py --problems $(PAPER_PROBLEMS)

# The benchmark leaderboard (conf/leaderboard/<size>.yaml): every searcher on every
# cell at equal budgets into outputs/leaderboard/<size>/ (running again resumes), then
# reports/leaderboard/ and the README summary (size=default); size=quick: about 1 min.
# SIZE=quick works too (make's variables are case-sensitive; a typo is refused).
size ?= $(if $(SIZE),$(SIZE),default)
LEADERBOARD_ARGS ?=
leaderboard: setup
	$(PY) scripts/make_leaderboard.py size=$(size) $(LEADERBOARD_ARGS)

# Tune one searcher of the leaderboard with Hydra's Optuna sweeper (TPE, SQLite study
# in outputs/tune/optuna.db; running again extends it) into conf/tuned/leaderboard/.
SEARCHER ?= $(if $(OPTIMIZER),$(OPTIMIZER),pso)
tune: setup
	$(PY) scripts/tune.py $(SEARCHER) size=$(size)

lint: setup
	$(VENV)/bin/ruff check pso_decpomdp scripts tests

clean:
	rm -rf $(VENV) build *.egg-info
