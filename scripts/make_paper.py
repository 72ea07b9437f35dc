"""Run the paper's whole study and write its report: ``make paper``.

For each problem (default: tiger and navigation) one Hydra multirun of PSO against
random search, ``trials`` (100) trials each, with the problem's default budget
(conf/budget/<problem>.yaml), into outputs/paper/<UTC stamp>/<problem>/; then the
figures, summary tables and README.md into reports/paper/ (replacing the old ones).

    python scripts/make_paper.py [--problems tiger navigation] [--trials 100]
        [--n-jobs 2] [--override KEY=VALUE ...] [--results outputs/paper/<stamp>]

``--results`` skips the runs and reports an earlier study directory again.
"""

from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def study_command(
    problem: str, trials: int, n_jobs: int, sweep_dir: Path, overrides: list[str]
) -> list[str]:
    """The decpomdp-pso arguments of one PSO-vs-random study."""
    return [
        "-m",
        f"problem={problem}",
        "optimizer=pso,random",
        f"trials={trials}",
        f"n_jobs={n_jobs}",
        "quiet=true",
        *overrides,
        f"hydra.sweep.dir={sweep_dir}",
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", nargs="+", default=["tiger", "navigation"])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--n-jobs", type=int, default=2)
    ap.add_argument(
        "--override",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="extra Hydra override for every study (e.g. iterations=5)",
    )
    ap.add_argument(
        "--results",
        type=Path,
        help="report this finished outputs/paper/<stamp> instead of running",
    )
    ap.add_argument("--output-root", type=Path, default=Path("outputs/paper"))
    ap.add_argument("--out", type=Path, default=Path("reports/paper"))
    from pso_decpomdp.path_options import blank_argument

    blank = blank_argument(sys.argv[1:] if argv is None else argv)
    if blank:
        print(f"make paper: error: {blank}", file=sys.stderr)
        return 2
    args = ap.parse_args(argv)
    os.chdir(REPO)  # relative paths in the report read from the repository root

    missing = [
        p
        for p in args.problems
        if not (REPO / "conf" / "problem" / f"{p}.yaml").exists()
    ]
    if missing and args.results is None:
        # Fail before any study runs, not after the first one.
        print(
            f"make paper: no problem config conf/problem/{missing[0]}.yaml; choose "
            "problems with --problems (make paper PAPER_PROBLEMS=tiger)",
            file=sys.stderr,
        )
        return 2
    root = args.results
    if root is None:
        stamp = datetime.now(UTC).strftime("%Y-%m-%d_%H-%M-%S")
        root = args.output_root / stamp
    studies, seconds, commands = {}, {}, {}
    for problem in args.problems:
        sweep_dir = root / problem
        command = study_command(
            problem, args.trials, args.n_jobs, sweep_dir, args.override
        )
        commands[problem] = "decpomdp-pso " + shlex.join(command)
        studies[problem] = sweep_dir
        if args.results is not None:
            continue
        print(f"make paper: {commands[problem]}", flush=True)
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "pso_decpomdp.experiment.cli", *command], check=False
        )
        seconds[problem] = time.perf_counter() - start
        if done.returncode != 0:
            print(
                f"make paper: the {problem} study failed (exit {done.returncode})",
                file=sys.stderr,
            )
            return done.returncode
        print(f"make paper: {problem} done in {seconds[problem]:.0f} s", flush=True)

    from pso_decpomdp.report.loading import ResultsError
    from pso_decpomdp.report.paper import write_paper_report

    args.out.mkdir(parents=True, exist_ok=True)
    for old in args.out.iterdir():  # the directory is make paper's own
        if old.suffix in {".png", ".pdf", ".svg", ".csv", ".md"}:
            old.unlink()
    try:
        # A reused study's command is not known for sure: print it only when run here.
        ran = commands if args.results is None else None
        written = write_paper_report(studies, args.out, seconds, ran)
    except ResultsError as err:
        print(f"make paper: error: {err}", file=sys.stderr)
        return 2
    from pso_decpomdp.report.loading import load_runs
    from pso_decpomdp.report.paper import update_headline, update_numbers

    if args.out.resolve() == (REPO / "reports" / "paper").resolve():
        # Only the repository's own report refreshes the numbers on the docs page
        # and the README's headline.
        run = load_runs(list(studies.values()))
        if update_numbers(REPO, run, seconds):
            print("make paper: updated the numbers in docs/paper.md")
        if update_headline(REPO, run):
            print("make paper: updated the headline in README.md")
    total = sum(seconds.values())
    print(
        f"make paper: {len(written)} files into {args.out} "
        f"(studies took {total:.0f} s); report: {written[-1]}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
