"""A reader of a run that is being written sees its last complete state: trials.csv
is written last, and the reader keeps the other tables to its trials."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pandas as pd

from pso_decpomdp import api
from pso_decpomdp.experiment.runner import run_trial
from pso_decpomdp.experiment.write import write_results
from pso_decpomdp.report.loading import ResultsError

TIGER = {"problem": "tiger", "optimizer": "pso"}  # the label columns


def _parts(setup):
    return setup.problem, setup.policy, setup.searcher


def test_a_reader_never_sees_a_half_written_run(tmp_path):
    problem, policy, optimizer = _parts(api.build("tiger", n_particles=4))
    results = [run_trial(t, 0, problem, policy, optimizer, 8) for t in range(12)]
    done = threading.Event()

    def write():  # a run that stores its trials one at a time
        for n in range(1, len(results) + 1):
            write_results(tmp_path, problem, results[:n], TIGER, 0)
        done.set()

    writer = threading.Thread(target=write)
    writer.start()
    seen, errors = 0, []
    for _ in range(100_000):  # bounded: the writer is done long before
        if done.is_set() and seen:
            break
        try:
            tables = api.read_results(tmp_path)
        except ResultsError as err:
            if "trials.csv" not in str(err):  # before the first trials.csv: no run
                errors.append(str(err))
            continue
        trials = set(tables["trials"]["trial"])
        assert set(tables["iterations"]["trial"]) == trials
        seen += 1
    writer.join()
    assert errors == [] and seen > 0
    final = api.read_results(tmp_path)
    assert sorted(final["trials"]["trial"]) == list(range(12))


def test_rows_of_trials_not_yet_in_trials_csv_are_left_out(tmp_path):
    problem, policy, optimizer = _parts(api.build("tiger", n_particles=4))
    results = [run_trial(t, 0, problem, policy, optimizer, 8) for t in range(3)]
    write_results(tmp_path, problem, results, TIGER, 0)
    older = pd.read_csv(tmp_path / "trials.csv")
    older[older["trial"] < 2].to_csv(tmp_path / "trials.csv", index=False)
    tables = api.read_results(tmp_path)
    assert sorted(set(tables["iterations"]["trial"])) == [0, 1]
    assert np.isfinite(tables["trials"]["best_fitness"]).all()


def test_trials_csv_is_the_last_file_a_run_writes(tmp_path, monkeypatch):
    from pso_decpomdp.experiment import write

    order = []
    for name in ("atomic_write_csv", "atomic_write_npz"):
        real = getattr(write, name)
        def record(*args, real=real, **kwargs):
            order.append(next(a for a in args if isinstance(a, Path)).name)
            return real(*args, **kwargs)

        monkeypatch.setattr(write, name, record)
    problem, policy, optimizer = _parts(api.build("navigation", n_particles=3))
    result = run_trial(0, 0, problem, policy, optimizer, 6, record_iterations=[0])
    write_results(tmp_path, problem, [result], {**TIGER, "problem": "navigation"}, 0)
    assert order[-1] == "trials.csv" and order.count("trials.csv") == 1
    assert {"iterations.csv", "paths.csv", "best_params.npz"} <= set(order)
