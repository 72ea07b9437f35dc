"""Issue 27's smaller cases, each a test that failed before its fix: the leaderboard
report's plan.json and a full disk, a blank best_fitness on an ok row, a stop
during make tune's summary, a stop inside a numba kernel."""

from __future__ import annotations

import errno
import json
import os
import runpy
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import run_report
from test_leaderboard_report import write_study

from pso_decpomdp import api
from pso_decpomdp.experiment.runner import run_trial
from pso_decpomdp.experiment.write import write_results
from pso_decpomdp.problems.tiger import PaperTiger
from pso_decpomdp.report.leaderboard.results import load_leaderboard
from pso_decpomdp.report.loading import ResultsError
from pso_decpomdp.rundir import signals

REPO = Path(__file__).resolve().parents[1]


def _parts(setup):
    return setup.problem, setup.policy, setup.searcher


@pytest.fixture
def study(tmp_path):
    (tmp_path / "results").mkdir()
    values = {("c", "pso"): [1.0], ("c", "random"): [0.5]}
    return write_study(tmp_path / "results", values)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda text: "\ufeff{\xe9".encode("latin-1", "replace") + b"\xff\xfe",
         "plan.json: not UTF-8 text"),
        (lambda text: text.replace('"optimum": 5.190812', '"optimum": NaN').encode(),
         "plan.json: not valid JSON .*NaN"),
        (lambda text: text.replace('"optimum": 5.190812', '"optimum": "3"').encode(),
         "optimum must be a number or null"),
        (lambda text: text.replace('"runs/pso-100/c"', '"../../elsewhere"').encode(),
         "is not inside the results directory"),
        (lambda text: text.replace('"budget": 100', '"budget": "100"', 1).encode(),
         "budget must be an integer"),
        (lambda text: b"[]", "plan.json: not a JSON object"),
    ],
)
def test_a_damaged_plan_is_one_line(study, change, message):
    path = study / "plan.json"
    text = path.read_text()
    assert '"optimum": 5.190812' in text and '"runs/pso-100/c"' in text
    path.write_bytes(change(text))
    with pytest.raises(ResultsError, match=message):
        load_leaderboard(study)


def test_a_full_disk_during_the_leaderboard_report_is_one_line(
    study, tmp_path, capsys, monkeypatch
):
    leaderboard = runpy.run_path(str(REPO / "scripts" / "make_leaderboard.py"))
    from pso_decpomdp.leaderboard import output

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "x"))

    monkeypatch.setattr(output, "replace_with", full)
    status = leaderboard["main"](["size=quick", "--report-only", "--results",
                                  str(study), "--out", str(tmp_path / "report")])
    err = capsys.readouterr().err.strip()
    assert status == 1 and "\n" not in err and "Traceback" not in err
    assert err == f"make leaderboard: error: {tmp_path / 'x'}: No space left on device"


def test_an_ok_row_without_best_fitness_is_refused(tmp_path):
    problem, policy, optimizer = _parts(api.build("tiger", n_particles=4))
    results = [run_trial(t, 0, problem, policy, optimizer, 8) for t in range(2)]
    labels = {"problem": "tiger", "optimizer": "pso"}
    write_results(tmp_path, problem, results, labels, 0)
    trials = pd.read_csv(tmp_path / "trials.csv")
    trials.loc[1, "best_fitness"] = np.nan
    trials.to_csv(tmp_path / "trials.csv", index=False)
    with pytest.raises(ResultsError, match="line 3 has status ok but no best_fitness"):
        api.read_results(tmp_path)
    done = run_report("figures", str(tmp_path))
    assert done.returncode == 2 and "status ok but no best_fitness" in done.stderr


class _StoppedInAKernel(PaperTiger):
    """A Tiger whose evaluation is stopped by a signal inside compiled code: numba
    reports the pending KeyboardInterrupt as a SystemError."""

    def evaluate(self, policy, params, rng):
        try:
            signals.interrupt(signal.SIGTERM, None)
        except KeyboardInterrupt as err:
            raise SystemError("<numba kernel> returned a result with an exception "
                              "set") from err
        return super().evaluate(policy, params, rng)


def test_a_stop_inside_a_kernel_is_an_interruption_not_a_failure(monkeypatch):
    monkeypatch.setattr(signals, "_received", [])
    monkeypatch.setattr(signals, "_armed", [True])
    problem = _StoppedInAKernel()
    _, policy, optimizer = _parts(api.build("tiger", n_particles=4))
    with pytest.raises(KeyboardInterrupt):
        run_trial(0, 0, problem, policy, optimizer, 8)


def test_a_real_error_without_a_signal_is_still_a_failed_trial(monkeypatch):
    monkeypatch.setattr(signals, "_received", [])

    class Broken(PaperTiger):
        def evaluate(self, policy, params, rng):
            raise SystemError("a genuine error")

    _, policy, optimizer = _parts(api.build("tiger", n_particles=4))
    result = run_trial(0, 0, Broken(), policy, optimizer, 8)
    assert result.status == "failed" and "SystemError: a genuine error" in result.error


STOP_IN_SUMMARY = """
import os, signal, sys, time, importlib.util
spec = importlib.util.spec_from_file_location("tune_script", sys.argv[1])
tune = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tune)
import pso_decpomdp.leaderboard.invocation as invocation
import pso_decpomdp.leaderboard.storage as storage

class FinishedSweep:
    stopped = None
    def run(self, command, env):
        return 0
    def close(self):
        pass

calls = []
def check_storage(path):
    calls.append(path)
    if len(calls) == 2:  # the summary's check: a SIGTERM arrives now
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(30)

invocation.Child = FinishedSweep
storage.check_storage = check_storage
sys.exit(tune.main(["pso", "size=quick", "--storage", sys.argv[2], "--no-write"]))
"""


def test_a_stop_during_the_tuning_summary_is_an_interruption(tmp_path):
    done = subprocess.run(
        [sys.executable, "-c", STOP_IN_SUMMARY, str(REPO / "scripts" / "tune.py"),
         str(tmp_path / "optuna.db")],
        check=False, capture_output=True, text=True, timeout=120, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert done.returncode == 130, (done.returncode, done.stderr[-500:])
    assert done.stderr.strip().splitlines()[-1].startswith(
        "make tune: interrupted during the summary")


def test_a_plan_with_its_numbers_is_still_read(study):
    plan = json.loads((study / "plan.json").read_text())
    assert load_leaderboard(study).plan == plan


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_evaluate_refuses_parameters_that_are_not_finite(value):
    setup = api.build("tiger")
    params = np.zeros(setup.policy.n_params)
    params[3] = value
    with pytest.raises(ValueError, match=f"row 0, column 3 is {value}"):
        api.evaluate(setup, params)
    assert api.evaluate(setup, np.zeros((2, setup.policy.n_params))).shape == (2,)


def test_a_results_path_that_is_a_file_or_a_device_is_named_for_what_it_is(tmp_path):
    problem, policy, optimizer = _parts(api.build("tiger", n_particles=4))
    write_results(tmp_path, problem, [run_trial(0, 0, problem, policy, optimizer, 8)],
                  {"problem": "tiger", "optimizer": "pso"}, 0)
    done = run_report("figures", str(tmp_path / "trials.csv"))
    assert done.returncode == 2 and "not a directory" in done.stderr
    iterations = tmp_path / "iterations.csv"
    iterations.unlink()
    iterations.symlink_to("/dev/zero")
    with pytest.raises(ResultsError, match="iterations.csv: a device, not a file"):
        api.read_results(tmp_path)
