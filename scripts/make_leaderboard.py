"""Run the benchmark leaderboard and write its report: ``make leaderboard``.

    python scripts/make_leaderboard.py [size=default|long|quick] [--results DIR]
        [--out reports/leaderboard] [--launcher joblib|slurm] [--hydra KEY=VALUE ...]
        [--report-only]

The study is conf/leaderboard/<size>.yaml. Its results go to outputs/leaderboard/
<size>/ (fixed, so running again resumes a killed study: finished trials are
reloaded, not recomputed); one Hydra multirun per (searcher, budget) with the joblib
launcher (``--launcher slurm``: the same jobs as SLURM array jobs through submitit).
Then the report goes to ``--out``; the repository's own reports are
reports/leaderboard (size=default) and reports/leaderboard-long (size=long); the
first also refreshes the summary in docs/leaderboard.md and the headline in
README.md. Relative paths are taken from the current directory. Bad input ends with
one line and exit status 2, before anything is written; ``--out`` is replaced only if
it holds nothing but an earlier report (pso_decpomdp/leaderboard/output.py).
SIGTERM, SIGHUP and Ctrl-C reach the running multirun, whose jobs keep their finished
trials; the study's time so far is in timing.json and the exit status is 130. One
make leaderboard per results directory at a time (a lock).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LAUNCHERS = ("joblib", "slurm", "submitit_local")


def launcher_overrides(name: str, n_jobs: int, extra: list[str]) -> list[str]:
    if name == "joblib":
        return ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={n_jobs}", *extra]
    return [f"hydra/launcher={name}", *extra]


def shown(path: Path) -> str:
    """A path as the report shows it: relative to the repository when inside it."""
    try:
        return str(path.resolve().relative_to(REPO))
    except ValueError:
        return str(path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "size",
        nargs="?",
        default="size=default",
        help="size=<name> of conf/leaderboard/<name>.yaml (default, quick)",
    )
    ap.add_argument("--results", type=Path, help="default outputs/leaderboard/<size>")
    ap.add_argument(
        "--out",
        type=Path,
        help="default reports/leaderboard (size=default), reports/leaderboard-long "
        "(size=long) or <results>/report",
    )
    ap.add_argument("--launcher", choices=LAUNCHERS, default="joblib")
    ap.add_argument(
        "--hydra",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="extra override for every multirun (e.g. hydra.launcher.partition=cpu)",
    )
    ap.add_argument("--report-only", action="store_true", help="report, do not run")
    from pso_decpomdp.path_options import blank_argument

    blank = blank_argument(sys.argv[1:] if argv is None else argv)
    if blank:
        print(f"make leaderboard: error: {blank}", file=sys.stderr)
        return 2
    args = ap.parse_args(argv)

    from pso_decpomdp.leaderboard.invocation import Timing
    from pso_decpomdp.leaderboard.output import check_out
    from pso_decpomdp.leaderboard.plan import (
        LOCK,
        check_root,
        claim_root,
        make_plan,
        write_cells,
        write_plan,
    )
    from pso_decpomdp.leaderboard.study import (
        StudyError,
        load_study,
        parse_size,
        study_path,
    )
    from pso_decpomdp.rundir import lifecycle

    # Paths as the caller gave them (from their directory); defaults in the repository.
    try:
        size = parse_size(args.size)
        root = (
            args.results.absolute()
            if args.results
            else REPO / "outputs" / "leaderboard" / size
        )
        default_report = size == "default" and args.results is None
        # The studies with a report of their own in the repository.
        committed = {"default": "leaderboard", "long": "leaderboard-long"}
        out = (
            args.out.absolute()
            if args.out
            else (
                REPO / "reports" / committed[size]
                if size in committed and args.results is None
                else root / "report"
            )
        )
        study = load_study(study_path(size))
        plan = make_plan(study)
        if args.report_only:
            if not root.is_dir():
                what = (
                    "not a directory" if root.exists() else "no such results directory"
                )
                raise StudyError(f"--results {root}: {what}")
        else:
            check_root(plan, root)
        check_out(out, root)
        timing = Timing(root, record=not args.report_only)
    except StudyError as err:
        print(f"make leaderboard: error: {err}", file=sys.stderr)
        return 2

    try:
        if args.report_only:
            return report(args, root, out, timing, default_report)
        root.mkdir(parents=True, exist_ok=True)
        with lifecycle.locked(root, hint="wait for it or choose another --results"):
            claim_root(plan, root)
            write_cells(plan, root)
            write_plan(plan, root)
            return run_study(args, plan, root, out, timing, default_report)
    except lifecycle.LockError as err:
        print(f"make leaderboard: error: {err} ({root / LOCK})", file=sys.stderr)
        return 2
    except OSError as err:  # a full disk, a results directory made read-only
        where = f"{err.filename}: " if err.filename else f"{root}: "
        print(f"make leaderboard: error: {where}{err.strerror or err}", file=sys.stderr)
        return 1


def run_study(args, plan, root: Path, out: Path, timing,
              default_report: bool) -> int:
    """Every (searcher, budget) multirun, then the report; 130 if stopped."""
    from pso_decpomdp.leaderboard.invocation import Child
    from pso_decpomdp.leaderboard.plan import worker_env

    study = plan.study
    env = worker_env()
    launcher = launcher_overrides(args.launcher, study.n_jobs, args.hydra)
    child = Child()
    try:
        return _run_multiruns(args, plan, root, out, timing, default_report, env,
                              launcher, child)
    finally:
        child.close()


def _run_multiruns(args, plan, root, out, timing, default_report, env, launcher,
                   child) -> int:
    from pso_decpomdp.leaderboard.plan import multirun_overrides
    from pso_decpomdp.leaderboard.study import searcher_budgets

    study = plan.study
    timing.begin()
    failures = []
    for searcher in study.searchers:
        for budget in searcher_budgets(study, searcher):
            if child.stopped:
                break
            command = multirun_overrides(plan, searcher, budget, root, launcher)
            if not command:
                continue
            print(
                f"make leaderboard: {searcher.name} at {budget:,}: "
                f"decpomdp-pso {shlex.join(command)}",
                flush=True,
            )
            begun = time.perf_counter()
            status = child.run(
                [sys.executable, "-m", "pso_decpomdp.experiment.cli", *command], env
            )
            timing.update()
            print(
                f"make leaderboard: {searcher.name} at {budget:,} done in "
                f"{time.perf_counter() - begun:.0f} s (exit {status})",
                flush=True,
            )
            if status != 0:
                failures.append(f"{searcher.name} at {budget:,} (exit {status})")
    timing.update()
    if child.stopped:
        print(
            f"make leaderboard: interrupted (signal {child.stopped}) after "
            f"{timing.runs[-1]:.0f} s; the finished trials are kept and timing.json "
            "counts this invocation: run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    if failures:
        # Failed trials are in their trials.csv and in the report; a job that
        # wrote nothing stops the report below, naming its file.
        print(
            f"make leaderboard: some jobs failed: {'; '.join(failures)}",
            file=sys.stderr,
        )
    status = report(args, root, out, timing, default_report)
    return status if status else (1 if failures else 0)


def report(args, root: Path, out: Path, timing, default_report: bool) -> int:
    """The report into ``out`` (replacing only an earlier report), docs summary and
    README headline."""
    from pso_decpomdp.leaderboard.output import replace_with
    from pso_decpomdp.leaderboard.study import StudyError
    from pso_decpomdp.report.leaderboard import (
        update_headline,
        update_summary,
        write_leaderboard,
    )
    from pso_decpomdp.report.leaderboard.build import (
        readme_headline,
        summary_markdown,
        tables,
    )
    from pso_decpomdp.report.leaderboard.results import load_leaderboard
    from pso_decpomdp.report.loading import ResultsError

    took_text = timing.text()
    try:
        written = replace_with(out, root, lambda fresh: write_leaderboard(
            root, fresh, took_text, label=shown(root)))
        if default_report and out == REPO / "reports" / "leaderboard":
            board = load_leaderboard(root)
            result = tables(board)
            text = summary_markdown(board, result)
            if took_text:
                text += f"\nWall time of the study: {took_text}.\n"
            if update_summary(REPO, text):
                print("make leaderboard: updated the summary in docs/leaderboard.md")
            if update_headline(REPO, readme_headline(board, result)):
                print("make leaderboard: updated the headline in README.md")
    except (ResultsError, StudyError) as err:
        print(f"make leaderboard: error: {err}", file=sys.stderr)
        return 2
    took = (f" (this invocation took {timing.runs[-1]:.0f} s)"
            if timing.runs and not args.report_only else "")
    print(f"make leaderboard: {len(written)} files into {out}{took}; "
          f"report: {written[-1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
