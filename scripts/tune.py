"""Tune one leaderboard searcher with Hydra's Optuna sweeper: ``make tune
SEARCHER=pso``.

    python scripts/tune.py SEARCHER [size=default] [--n-trials N] [--n-jobs 2]
        [--storage outputs/tune/optuna.db] [--no-write]

Every searcher gets the same effort: ``tuning.n_trials`` TPE trials (seed
``tuning.seed``), each scored on the study's ``tuning.cells`` with ``tuning.trials``
trials of ``tuning.budget`` evaluated policies per cell, over the searcher's
``search_space`` (conf/leaderboard/<size>.yaml). The Optuna study lives in SQLite
(``--storage``, study name <size>-<searcher>), so running again resumes and extends
it. The best values go to conf/tuned/leaderboard/<searcher>.yaml with a comment that
gives the command, the budget and the score (and the defaults' score beside it).
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def sweep_command(study, searcher, size: str, storage: Path, n_trials: int,
                  n_jobs: int) -> list[str]:
    """Arguments of the tuning multirun (python -m pso_decpomdp.leaderboard.tune)."""
    launcher = (["hydra/launcher=joblib", f"hydra.launcher.n_jobs={n_jobs}"]
                if n_jobs > 1 else [])
    return [
        "-m",
        f"size={size}",
        f"searcher={searcher.name}",
        f"optimizer={searcher.optimizer}",
        f"policy={searcher.policy}",
        # A searched population must not be pinned as well (the fixed value would win).
        *(f"{key}={searcher.population}" for key in searcher.population_keys
          if key not in searcher.search_space),
        f"hydra.sweeper.storage=sqlite:///{storage.resolve()}",
        f"hydra.sweeper.study_name={size}-{searcher.name}",
        f"hydra.sweeper.n_trials={n_trials}",
        f"hydra.sweeper.n_jobs={n_jobs}",
        f"hydra.sweeper.sampler.seed={study.tuning.seed}",
        f"hydra.sweep.dir={(storage.parent / f'{size}-{searcher.name}').resolve()}",
        *launcher,
        *(f"{key}={space}" for key, space in searcher.search_space.items()),
    ]


def default_score(size: str, searcher) -> float:
    """The objective of the searcher's defaults (its config, no tuned values)."""
    from hydra import compose, initialize_config_module

    from pso_decpomdp.leaderboard.tune import objective

    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose("tune", overrides=[
            f"size={size}", f"searcher={searcher.name}",
            f"optimizer={searcher.optimizer}", f"policy={searcher.policy}",
            *(f"{key}={searcher.population}" for key in searcher.population_keys),
        ])
        return objective(cfg)


def tuned_yaml(best: dict, lines: list[str]) -> str:
    """The tuned file: provenance comments, then the values as nested YAML."""
    import yaml

    nested: dict = {}
    for key, value in sorted(best.items()):
        node = nested
        *parents, leaf = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = round(value, 6) if isinstance(value, float) else value
    head = "# @package _global_\n" + "".join(f"# {line}\n" for line in lines)
    return head + yaml.safe_dump(nested, sort_keys=False)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("searcher")
    ap.add_argument("size", nargs="?", default="size=default")
    ap.add_argument("--n-trials", type=int, help="default: the study's tuning.n_trials")
    ap.add_argument("--n-jobs", type=int, default=2, help="Optuna trials in parallel")
    ap.add_argument("--storage", type=Path,
                    help="default outputs/tune/optuna.db (in the repository)")
    ap.add_argument("--no-write", action="store_true", help="do not write conf/tuned")
    from pso_decpomdp.path_options import blank_argument

    blank = blank_argument(sys.argv[1:] if argv is None else argv)
    if blank:
        print(f"make tune: error: {blank}", file=sys.stderr)
        return 2
    args = ap.parse_args(argv)
    # A given path is the caller's (from their directory); the default the repository's.
    args.storage = (args.storage.absolute() if args.storage
                    else REPO / "outputs" / "tune" / "optuna.db")
    os.chdir(REPO)

    from pso_decpomdp.leaderboard.invocation import Child
    from pso_decpomdp.leaderboard.plan import make_plan, worker_env
    from pso_decpomdp.leaderboard.storage import check_storage
    from pso_decpomdp.leaderboard.study import (
        StudyError,
        load_study,
        parse_size,
        study_path,
    )

    try:
        size = parse_size(args.size)
        study = load_study(study_path(size))
        make_plan(study)  # the tuning cells exist
        searcher = next((s for s in study.searchers if s.name == args.searcher), None)
        if searcher is None:
            raise StudyError(
                f"searcher {args.searcher!r} is not in conf/leaderboard/{size}.yaml "
                f"(searchers: {', '.join(s.name for s in study.searchers)})"
            )
        if not searcher.search_space:
            raise StudyError(f"searchers.{searcher.name}.search_space is empty: "
                             "nothing to tune")
        if not study.tuning.cells:
            raise StudyError("tuning.cells is empty: no cell to tune on")
        if args.n_trials is not None and args.n_trials < 1:
            raise StudyError(f"--n-trials must be >= 1, got {args.n_trials}")
        if args.n_jobs < 1:
            raise StudyError(f"--n-jobs must be >= 1, got {args.n_jobs}")
        check_storage(args.storage)
    except StudyError as err:
        print(f"make tune: error: {err}", file=sys.stderr)
        return 2
    n_trials = args.n_trials or study.tuning.n_trials
    args.storage.parent.mkdir(parents=True, exist_ok=True)
    command = sweep_command(study, searcher, size, args.storage, n_trials, args.n_jobs)
    # Printed (and recorded) with paths relative to the repository.
    printed = (
        "python -m pso_decpomdp.leaderboard.tune " + shlex.join(command)
    ).replace(f"{REPO}/", "")
    print(f"make tune: {printed}", flush=True)
    child = Child()  # SIGTERM, SIGHUP and Ctrl-C reach the sweep (and its workers)
    status = child.run(
        [sys.executable, "-m", "pso_decpomdp.leaderboard.tune", *command], worker_env()
    )
    child.close()
    if child.stopped:
        print(
            f"make tune: interrupted (signal {child.stopped}); the finished Optuna "
            f"trials are in {args.storage}: run the same command again to extend it",
            file=sys.stderr,
        )
        return 130
    if status != 0:
        print(f"make tune: the tuning multirun failed (exit {status})", file=sys.stderr)
        return status
    from pso_decpomdp.rundir import signals

    signals.install()  # a stop during the summary is an interruption, not a kill
    try:
        return summarize(args, study, searcher, size, printed)
    except KeyboardInterrupt:
        print(
            f"make tune: interrupted during the summary; the finished Optuna trials "
            f"are in {args.storage}: run the same command again to summarize them",
            file=sys.stderr,
        )
        return 130


def summarize(args, study, searcher, size: str, printed: str) -> int:
    """The best trial against the defaults, printed and written to conf/tuned."""
    import optuna

    from pso_decpomdp.leaderboard.storage import check_storage
    from pso_decpomdp.leaderboard.study import StudyError, tuned_path
    from pso_decpomdp.rundir.io import atomic_write_bytes

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        check_storage(args.storage)  # damaged or locked meanwhile: one line too
        record = optuna.load_study(study_name=f"{size}-{searcher.name}",
                                   storage=f"sqlite:///{args.storage.resolve()}")
        complete = [t for t in record.trials if t.state.name == "COMPLETE"]
        best = record.best_trial
    except StudyError as err:
        print(f"make tune: error: {err}", file=sys.stderr)
        return 2
    except (KeyError, ValueError) as err:  # no such study, or no finished trial
        print(f"make tune: error: --storage {args.storage}: {err}", file=sys.stderr)
        return 2
    baseline = default_score(size, searcher)
    tuning = study.tuning
    lines = [
        (
            f"Tuned for the leaderboard on {datetime.now(UTC):%Y-%m-%d} by "
            "scripts/tune.py "
            f"{searcher.name} size={size} (make tune SEARCHER={searcher.name}):"
        ),
        f"  {printed}",
        (
            f"Optuna TPE (hydra-optuna-sweeper), {len(complete)} trials in study "
            f"{size}-{searcher.name} of {args.storage}; best: trial {best.number}."
        ),
        (
            f"Tuning cells: {', '.join(tuning.cells)}; {tuning.trials} trials x "
            f"{tuning.budget:,} evaluated policies per cell, seed {tuning.seed}."
        ),
        (
            "Score (mean relative gap to the optimum, lower is better): "
            f"{best.value:.4g}; "
            f"the defaults score {baseline:.4g}."
        ),
    ]
    print("make tune: " + "\nmake tune: ".join(lines))
    if not args.no_write:
        path = tuned_path(study.name, searcher.name)
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, tuned_yaml(dict(best.params), lines).encode())
        print(f"make tune: wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
