"""End-to-end runs of the installed ``decpomdp-pso`` command in temporary
directories."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import CLI, REPO, run_cli, run_dirs, run_report

TINY = ("trials=3", "iterations=4", "n_particles=5")


def test_run_writes_every_output_file(tmp_path):
    done = run_cli(*TINY, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (run,) = run_dirs(tmp_path / "outputs")
    trials = pd.read_csv(run / "trials.csv")
    assert len(trials) == 3 and set(trials.problem) == {"tiger"}
    assert set(trials.optimizer) == {"pso"} and (trials.n_evaluations == 20).all()
    iterations = pd.read_csv(run / "iterations.csv")
    assert len(iterations) == 3 * 4
    saved = np.load(run / "best_params.npz")
    assert saved["params"].shape == (3, 126)
    np.testing.assert_array_equal(saved["best_fitness"], trials.best_fitness)
    config = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())
    assert config["trials"] == 3 and config["optimizer"]["w"] == 0.7  # tuned for tiger
    assert not (tmp_path / ".hydra").exists()  # runs do not change directory


def test_same_seed_same_csvs_for_one_and_two_jobs(tmp_path):
    tables = []
    for n_jobs in (1, 2):
        out = tmp_path / f"jobs{n_jobs}"
        done = run_cli(*TINY, f"n_jobs={n_jobs}", f"hydra.run.dir={out}", cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        tables.append(
            {n: pd.read_csv(out / f"{n}.csv") for n in ("trials", "iterations")}
        )
    pd.testing.assert_frame_equal(tables[0]["iterations"], tables[1]["iterations"])
    pd.testing.assert_frame_equal(
        tables[0]["trials"].drop(columns="wall_time_s"),
        tables[1]["trials"].drop(columns="wall_time_s"),
    )


def test_a_trials_seed_reruns_that_trial_alone(tmp_path):
    whole, alone = tmp_path / "whole", tmp_path / "alone"
    done = run_cli(*TINY, "seed=5", f"hydra.run.dir={whole}", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    trials = pd.read_csv(whole / "trials.csv")
    assert list(trials.seed) == ["5/0", "5/1", "5/2"]  # each trial's own
    root, trial = trials.seed[2].split("/")  # docs/usage.md: seed=S trial_offset=i
    done = run_cli(*TINY, f"seed={root}", f"trial_offset={trial}", "trials=1",
                   f"hydra.run.dir={alone}", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    again = pd.read_csv(alone / "trials.csv")
    pd.testing.assert_frame_equal(
        again.drop(columns="wall_time_s"),
        trials.iloc[[2]].reset_index(drop=True).drop(columns="wall_time_s"))
    iterations = pd.read_csv(whole / "iterations.csv")
    pd.testing.assert_frame_equal(
        pd.read_csv(alone / "iterations.csv"),
        iterations[iterations.trial == 2].reset_index(drop=True))


@pytest.mark.parametrize(
    "override, message",
    [
        ("trials=abc", "trials"),
        ("optimizer.foo=1", "foo"),
        ("optimizer=nope", "nope"),
        ("bogus=1", "bogus"),
        ("trials=0", "trials must be >= 1"),
        ("n_particles=0", "n_particles must be >= 1"),
        ("iterations=-2", "iterations must be >= 1"),
        ("policy.hidden=0", "policy.hidden must be"),
        ("optimizer.w=-1", "optimizer.w must be"),
        ("optimizer.topology=star", "optimizer.topology must be"),
        ("n_jobs=0", "n_jobs"),
    ],
)
def test_bad_config_fails_before_any_trial(tmp_path, override, message):
    done = run_cli(*TINY, override, cwd=tmp_path)
    assert done.returncode != 0
    assert message in done.stderr
    assert run_dirs(tmp_path) == []


def test_existing_results_are_never_overwritten(tmp_path):
    out = tmp_path / "run"
    assert run_cli(*TINY, f"hydra.run.dir={out}", cwd=tmp_path).returncode == 0
    before = (out / "trials.csv").read_bytes()
    again = run_cli(*TINY, "seed=99", f"hydra.run.dir={out}", cwd=tmp_path)
    assert again.returncode != 0 and "different config (seed: 0 -> 99)" in again.stderr
    assert (out / "trials.csv").read_bytes() == before


def test_results_without_a_fingerprint_are_never_overwritten(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "trials.csv").write_text("somebody's results\n")
    again = run_cli(*TINY, f"hydra.run.dir={out}", cwd=tmp_path)
    assert (
        again.returncode != 0 and "already holds results (trials.csv)" in again.stderr
    )
    assert (out / "trials.csv").read_text() == "somebody's results\n"


def test_multirun_sweep_with_the_basic_launcher(tmp_path):
    done = run_cli("-m", *TINY, "optimizer.w=0.4,0.7", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    runs = run_dirs(tmp_path / "outputs" / "multirun")
    assert [r.name for r in runs] == ["0", "1"]
    ws = [
        yaml.safe_load((r / ".hydra" / "config.yaml").read_text())["optimizer"]["w"]
        for r in runs
    ]
    assert ws == [0.4, 0.7]
    (sweep_dir,) = {r.parent for r in runs}
    sweep = pd.read_csv(
        sweep_dir / "sweep.csv"
    )  # written by the end-of-multirun callback
    assert list(sweep["optimizer.w"]) == [0.4] * 3 + [0.7] * 3
    for run in runs:
        rows = sweep[sweep.job == int(run.name)].drop(columns=["job", "optimizer.w"])
        pd.testing.assert_frame_equal(
            rows.reset_index(drop=True),
            pd.read_csv(run / "trials.csv"),
            check_dtype=False,
        )


def test_sweep_command_merges_the_jobs_that_finished(tmp_path):
    done = run_cli("-m", *TINY, "optimizer.w=0.4,0.5,0.7", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (sweep_dir,) = {r.parent for r in run_dirs(tmp_path / "outputs" / "multirun")}
    for name in ("trials.csv", "iterations.csv", "sweep.csv"):  # job 1 "died" early
        (sweep_dir / ("1" if name != "sweep.csv" else "") / name).unlink()
    merged = run_report("sweep", str(sweep_dir))
    assert merged.returncode == 0, merged.stderr
    assert "jobs 1 wrote no trials.csv" in merged.stderr
    sweep = pd.read_csv(sweep_dir / "sweep.csv")
    assert sorted(set(sweep.job)) == [0, 2] and set(sweep["optimizer.w"]) == {0.4, 0.7}


def test_runs_started_in_the_same_second_get_their_own_directories(tmp_path):
    cmd = [str(CLI), f"output_root={tmp_path / 'outputs'}", "quiet=true", *TINY]
    procs = [subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE) for _ in range(3)]
    assert all(p.wait(timeout=120) == 0 for p in procs)
    runs = run_dirs(tmp_path / "outputs")
    assert len(runs) == 3  # a shared directory would have refused the second writer


def test_random_search_runs_with_the_same_budget(tmp_path):
    done = run_cli(*TINY, "optimizer=random", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (run,) = run_dirs(tmp_path / "outputs")
    trials = pd.read_csv(run / "trials.csv")
    assert set(trials.optimizer) == {"random"} and (trials.n_evaluations == 20).all()


@pytest.mark.slow
def test_regular_install_finds_its_configs_from_another_directory(tmp_path):
    """Build a wheel, install it (no editable finder involved) and run it elsewhere."""
    wheel_dir, target = tmp_path / "wheel", tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(wheel_dir),
            str(REPO),
        ],
        check=True,
        timeout=300,
    )
    (wheel,) = wheel_dir.glob("*.whl")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "-q",
            "--target",
            str(target),
            str(wheel),
        ],
        check=True,
        timeout=300,
    )
    work = tmp_path / "elsewhere"
    work.mkdir()
    code = (
        "import pso_decpomdp, sys; print(pso_decpomdp.__file__); "
        "from pso_decpomdp.experiment.cli import main; sys.argv[0] = 'decpomdp-pso'; "
        "main()"
    )

    def installed(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-c", code, *args],
            check=False,
            cwd=work,
            capture_output=True,
            text=True,
            timeout=300,
            env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"},
        )

    done = installed(f"output_root={work / 'out'}", "quiet=true", *TINY)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(str(target))  # the installed copy, not the repo
    assert len(run_dirs(work / "out")) == 1
    # A bundled benchmark by name: the .dpomdp files and optima ship in the wheel.
    done = installed(f"output_root={work / 'fin'}", "quiet=true", *TINY,
                     "problem=dpomdp", "problem.instance=dectiger", "problem.horizon=2")
    assert done.returncode == 0, done.stderr
    (run,) = run_dirs(work / "fin")
    trials = pd.read_csv(run / "trials.csv")
    assert (trials.instance == "dectiger").all() and (trials.optimum == -4.0).all()
    assert "known optimum -4: reached by" in done.stdout


def test_progress_bar_is_quiet_off_a_terminal(tmp_path):
    done = run_cli(*TINY, "quiet=false", cwd=tmp_path)
    assert done.returncode == 0 and "trials:" not in done.stderr


def test_an_in_process_run_leaves_the_test_process_as_it_was(tmp_path):
    """conftest.run_cli restores what the command changes: a caller's compose
    context, HydraConfig, the working directory, signal handlers and logging."""
    import logging
    import os
    import signal

    from hydra import compose, initialize_config_module
    from hydra.core.hydra_config import HydraConfig

    handlers = [signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)]
    root_handlers, cwd = list(logging.getLogger().handlers), os.getcwd()
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        assert run_cli(*TINY, cwd=tmp_path).returncode == 0
        assert run_cli("-m", *TINY, "seed=1,2", cwd=tmp_path).returncode == 0
        assert compose("config", overrides=["trials=7"]).trials == 7
    assert not HydraConfig.initialized() and os.getcwd() == cwd
    assert [signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)] == handlers
    assert logging.getLogger().handlers == root_handlers
