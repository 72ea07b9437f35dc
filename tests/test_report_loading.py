"""Reading result CSVs and multirun directories; bad files give errors naming them."""

import pandas as pd
import pytest
from report_synthetic import pso_inertia_sweep, tiger_multirun, write_job

from pso_decpomdp.report import collect_sweep, load_run, swept_columns, write_sweep_csv
from pso_decpomdp.report.cli import main
from pso_decpomdp.report.loading import (
    TRIALS_COLUMNS,
    ResultsError,
    read_layout,
    read_overrides,
    read_table,
)


def test_load_multirun_concatenates_jobs_with_labels(tmp_path):
    run = load_run(tiger_multirun(tmp_path / "sweep"))
    assert run.problems() == ["tiger"]
    assert sorted(run.trials["label"].unique()) == ["pso", "random"]
    assert list(run.trials["job"].unique()) == ["0", "1"]
    assert len(run.iterations) == 2 * 8 * 6
    assert run.paths is None and run.layout is None


def test_load_single_run_directory(tmp_path):
    write_job(tmp_path / "run", "tiger", "pso", [144.0, 100.0])
    run = load_run(tmp_path / "run")
    assert list(run.trials["job"].unique()) == [""]
    assert list(run.trials["label"].unique()) == ["pso"]


def test_swept_values_tell_labels_apart(tmp_path):
    run = load_run(pso_inertia_sweep(tmp_path / "sweep"))
    assert list(dict.fromkeys(run.trials["label"])) == [
        "pso w=0.4",
        "pso w=0.7",
        "random",
    ]


def test_missing_file_is_named(tmp_path):
    job = tiger_multirun(tmp_path / "sweep") / "1"
    (job / "iterations.csv").unlink()
    with pytest.raises(ResultsError, match=r"1/iterations\.csv: file not found"):
        load_run(tmp_path / "sweep")


def test_missing_column_is_named(tmp_path):
    path = tmp_path / "trials.csv"
    pd.DataFrame({"problem": ["tiger"], "optimizer": ["pso"]}).to_csv(path, index=False)
    with pytest.raises(ResultsError) as err:
        read_table(path, TRIALS_COLUMNS)
    message = str(err.value)
    assert (
        str(path) in message
        and "missing column(s) trial, seed, best_fitness" in message
    )


def test_non_numeric_value_is_named_with_its_line(tmp_path):
    job = write_job(tmp_path / "run", "tiger", "pso", [144.0, 100.0])
    text = (job / "trials.csv").read_text().replace("100.0", "oops")
    (job / "trials.csv").write_text(text)
    with pytest.raises(
        ResultsError,
        match=r"trials\.csv: column best_fitness needs "
        r"numbers, got 'oops' on line 3",
    ):
        load_run(job)


@pytest.mark.parametrize(
    "content, message",
    [
        ("", "file is empty"),
        (",".join(TRIALS_COLUMNS) + "\n", "no data rows"),
        ('problem,"optimizer\n\x00\x01', "not a readable CSV"),
    ],
)
def test_empty_or_broken_files_are_named(tmp_path, content, message):
    path = tmp_path / "trials.csv"
    path.write_text(content)
    with pytest.raises(ResultsError, match=message) as err:
        read_table(path, TRIALS_COLUMNS)
    assert str(path) in str(err.value)


def test_directory_without_runs_is_an_error(tmp_path):
    with pytest.raises(ResultsError, match="no such results directory"):
        load_run(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ResultsError, match="neither a run directory"):
        load_run(tmp_path / "empty")


def test_layout_kinds_are_checked(tmp_path):
    path = tmp_path / "layout.csv"
    path.write_text("kind,index,x0,y0,x1,y1\nwall,0,0,0,1,1\n")
    with pytest.raises(ResultsError, match=r"layout\.csv: unknown kind\(s\) wall"):
        read_layout(path)
    path.write_text("kind,index,x0,y0,x1,y1\nsegment,0,0,0,,\n")
    with pytest.raises(ResultsError, match="a segment row needs x1 and y1"):
        read_layout(path)


def test_overrides_are_typed(tmp_path):
    hydra = tmp_path / ".hydra"
    hydra.mkdir()
    (hydra / "overrides.yaml").write_text(
        "- optimizer=pso\n- optimizer.w=0.4\n- trials=3\n- +extra=[1,2]\n"
        "- hydra.sweep.dir=/x\n- quiet=true\n"
    )
    assert read_overrides(tmp_path) == {
        "optimizer": "pso",
        "optimizer.w": 0.4,
        "trials": 3,
        "extra": "[1,2]",
        "quiet": True,
    }


def test_collect_sweep_has_the_swept_values_as_columns(tmp_path):
    sweep = collect_sweep(pso_inertia_sweep(tmp_path / "sweep"))
    assert swept_columns(sweep) == ["optimizer.w"]  # seed is constant, problem a column
    assert list(sweep.columns[: len(TRIALS_COLUMNS)]) == list(TRIALS_COLUMNS)
    by_job = sweep.groupby("job")["optimizer.w"].first()
    assert by_job[0] == 0.4 and by_job[1] == 0.7 and pd.isna(by_job[2])
    assert len(sweep) == 12
    iterations = collect_sweep(tmp_path / "sweep", table="iterations")
    assert len(iterations) == 12 * 6 and "optimizer.w" in iterations


def test_sweep_csv_command(tmp_path, capsys):
    sweep_dir = tiger_multirun(tmp_path / "sweep")
    assert main(["sweep", str(sweep_dir)]) == 0
    written = pd.read_csv(sweep_dir / "sweep.csv")
    assert len(written) == 16 and set(written["job"]) == {0, 1}
    assert write_sweep_csv(sweep_dir, tmp_path / "s.csv") == tmp_path / "s.csv"


def test_cli_names_the_bad_file_and_exits_2(tmp_path, capsys):
    job = tiger_multirun(tmp_path / "sweep") / "0"
    (job / "trials.csv").write_text("problem,optimizer\ntiger,pso\n")
    assert main(["figures", str(tmp_path / "sweep")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "0/trials.csv: missing column(s)" in err


def test_failed_trials_are_left_out_of_figures_and_statistics(tmp_path):
    from pso_decpomdp.report.stats import summarize

    job = write_job(tmp_path / "run", "tiger", "pso", [144.0, 100.0, 100.0])
    trials = pd.read_csv(job / "trials.csv")
    trials["status"], trials["error"] = "ok", ""
    trials.loc[1, ["best_fitness", "status", "error"]] = [
        float("nan"),
        "failed",
        "boom",
    ]
    trials.to_csv(job / "trials.csv", index=False)
    run = load_run(job)
    assert list(run.trials.best_fitness) == [144.0, 100.0]
    summary = summarize(run.trials)
    assert summary["mean"].iloc[0] == 122.0
    trials["status"] = "failed"
    trials.to_csv(job / "trials.csv", index=False)
    with pytest.raises(ResultsError, match="every trial failed"):
        load_run(job)


def _trials_with_seeds(path, seeds):
    pd.DataFrame({"problem": "tiger", "optimizer": "pso", "trial": [0, 1],
                  "seed": seeds, "best_fitness": [1.0, 2.0], "n_evaluations": 5,
                  "n_nonfinite": 0, "wall_time_s": 0.1}).to_csv(path, index=False)
    return path


@pytest.mark.parametrize("seeds", [["7/0", "7/1"], [7, 7]])  # the trial's, or old root
def test_a_trials_seed_is_its_own_or_the_old_root(tmp_path, seeds):
    frame = read_table(_trials_with_seeds(tmp_path / "t.csv", seeds), TRIALS_COLUMNS)
    assert list(frame.trial) == [0, 1]


@pytest.mark.parametrize("seeds, message", [
    (["7/0", "7/0"], "seed '7/0' belongs to trial 0, not 1 on line 3"),
    (["7/0", "x"], "seed 'x' is not S/trial"),
])
def test_a_seed_of_another_trial_is_refused(tmp_path, seeds, message):
    path = _trials_with_seeds(tmp_path / "t.csv", seeds)
    with pytest.raises(ResultsError, match=message):
        read_table(path, TRIALS_COLUMNS)
