"""Run the benchmark leaderboard and write its report: ``make leaderboard``.

    python scripts/make_leaderboard.py [size=default|quick] [--results DIR]
        [--out reports/leaderboard] [--launcher joblib|slurm] [--hydra KEY=VALUE ...]
        [--report-only]

The study is conf/leaderboard/<size>.yaml. Its results go to outputs/leaderboard/
<size>/ (fixed, so running again resumes a killed study: finished trials are
reloaded, not recomputed); one Hydra multirun per (searcher, budget) with the joblib
launcher (``--launcher slurm``: the same jobs as SLURM array jobs through submitit).
Then the report goes to ``--out``; the repository's own report (reports/leaderboard,
size=default) also refreshes the summary in README.md. Bad input ends with one line
and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LAUNCHERS = ("joblib", "slurm", "submitit_local")


def launcher_overrides(name: str, n_jobs: int, extra: list[str]) -> list[str]:
    if name == "joblib":
        return ["hydra/launcher=joblib", f"hydra.launcher.n_jobs={n_jobs}", *extra]
    return [f"hydra/launcher={name}", *extra]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("size", nargs="?", default="size=default",
                    help="size=<name> of conf/leaderboard/<name>.yaml (default, quick)")
    ap.add_argument("--results", type=Path, help="default outputs/leaderboard/<size>")
    ap.add_argument("--out", type=Path, help="default reports/leaderboard (size=default)"
                    " or <results>/report")
    ap.add_argument("--launcher", choices=LAUNCHERS, default="joblib")
    ap.add_argument("--hydra", action="append", default=[], metavar="KEY=VALUE",
                    help="extra override for every multirun (e.g. hydra.launcher.partition=cpu)")
    ap.add_argument("--report-only", action="store_true", help="report, do not run")
    args = ap.parse_args(argv)
    os.chdir(REPO)

    from pso_decpomdp.leaderboard.plan import (
        claim_root,
        make_plan,
        multirun_overrides,
        worker_env,
        write_cells,
        write_plan,
    )
    from pso_decpomdp.leaderboard.study import (
        StudyError,
        load_study,
        parse_size,
        searcher_budgets,
        study_path,
    )
    from pso_decpomdp.report.leaderboard import update_readme, write_leaderboard
    from pso_decpomdp.report.leaderboard.build import summary_markdown, tables
    from pso_decpomdp.report.leaderboard.results import load_leaderboard
    from pso_decpomdp.report.loading import ResultsError

    try:
        size = parse_size(args.size)
        root = args.results or Path("outputs/leaderboard") / size
        default_report = size == "default" and args.results is None
        out = args.out or (
            Path("reports/leaderboard") if default_report else root / "report")
        study = load_study(study_path(size))
        plan = make_plan(study)
        if not args.report_only:
            claim_root(plan, root)
            write_cells(plan, root)
            write_plan(plan, root)
    except StudyError as err:
        print(f"make leaderboard: error: {err}", file=sys.stderr)
        return 2

    env = worker_env()
    launcher = launcher_overrides(args.launcher, study.n_jobs, args.hydra)
    start = time.perf_counter()
    failures = []
    for searcher in [] if args.report_only else study.searchers:
        for budget in searcher_budgets(study, searcher):
            command = multirun_overrides(plan, searcher, budget, root, launcher)
            if not command:
                continue
            print(f"make leaderboard: {searcher.name} at {budget:,}: "
                  f"decpomdp-pso {shlex.join(command)}", flush=True)
            begun = time.perf_counter()
            done = subprocess.run([sys.executable, "-m", "pso_decpomdp.experiment.cli", *command],
                                  env=env, check=False)
            print(f"make leaderboard: {searcher.name} at {budget:,} done in "
                  f"{time.perf_counter() - begun:.0f} s (exit {done.returncode})",
                  flush=True)
            if done.returncode != 0:
                failures.append(f"{searcher.name} at {budget:,} (exit {done.returncode})")
    # Wall time of every invocation (a resumed or extended study has several): the
    # study's time is their sum, not the last one's.
    timing = root / "timing.json"
    runs = json.loads(timing.read_text()).get("runs", []) if timing.is_file() else []
    if not args.report_only:
        runs.append(time.perf_counter() - start)
        timing.write_text(json.dumps({"runs": runs}) + "\n")
    took_text = f"{sum(runs) / 60:.1f} min" if runs else ""
    if len(runs) > 1:
        took_text += f" over {len(runs)} invocations (resumed or extended)"
    if failures:
        # Failed trials are in their trials.csv and in the report; a job that
        # wrote nothing stops the report below, naming its file.
        print(f"make leaderboard: some jobs failed: {'; '.join(failures)}", file=sys.stderr)
    try:
        for old in out.glob("*") if out.is_dir() else []:
            if old.suffix in {".png", ".pdf", ".csv", ".md"}:
                old.unlink()
        written = write_leaderboard(root, out, took_text)
        if default_report and out.resolve() == (REPO / "reports/leaderboard").resolve():
            board = load_leaderboard(root)
            text = summary_markdown(board, tables(board))
            if took_text:
                text += f"\nWall time of the study: {took_text}.\n"
            if update_readme(REPO / "README.md", text):
                print("make leaderboard: updated the summary in README.md")
    except ResultsError as err:
        print(f"make leaderboard: error: {err}", file=sys.stderr)
        return 2
    took = f" (this invocation took {runs[-1]:.0f} s)" if runs and not args.report_only else ""
    print(f"make leaderboard: {len(written)} files into {out}{took}; report: {written[-1]}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
