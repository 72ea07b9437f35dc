"""Command line of the report, ``decpomdp-pso-report`` (or ``python -m
pso_decpomdp.report``):

    decpomdp-pso-report figures [DIR ...] [--out OUT]
    decpomdp-pso-report sweep DIR [--out FILE]
    decpomdp-pso-report paper --study tiger=DIR [--study ...] --out OUT
    decpomdp-pso-report benchmarks [--csv]
    decpomdp-pso-report pettingzoo RUN [--out OUT]

A missing or malformed CSV ends with one line naming the file and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pso_decpomdp.path_options import blank_argument
from pso_decpomdp.report.loading import ResultsError


def _figures(args: argparse.Namespace) -> int:
    from pso_decpomdp.report.build import latest_results, write_report

    dirs = args.dirs or [latest_results(args.output_root)]
    if args.out is not None and len(dirs) > 1:
        written = write_report(dirs, args.out)
        print(f"{len(written)} files into {args.out}")
        return 0
    for run_dir in dirs:
        out = args.out if args.out is not None else Path(run_dir) / "figures"
        written = write_report(run_dir, out)
        print(f"{run_dir}: {len(written)} files into {out}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from pso_decpomdp.report.sweep import write_sweep_csv

    print(write_sweep_csv(args.dir, args.out))
    return 0


def _paper(args: argparse.Namespace) -> int:
    from pso_decpomdp.report.paper import write_paper_report

    studies = {}
    for item in args.study:
        problem, sep, directory = item.partition("=")
        if not sep:
            raise SystemExit(f"--study needs PROBLEM=DIR, got {item!r}")
        studies[problem] = Path(directory)
    written = write_paper_report(studies, args.out)
    print(f"{len(written)} files into {args.out}; report: {written[-1]}")
    return 0


def _benchmarks(args: argparse.Namespace) -> int:
    from pso_decpomdp.benchmarks.catalog import benchmark_table, markdown

    table = benchmark_table()
    print(table.to_csv(index=False) if args.csv else markdown(table), end="\n")
    return 0


def _pettingzoo(args: argparse.Namespace) -> int:
    from pso_decpomdp.report.pettingzoo import write_pettingzoo

    written = write_pettingzoo(args.run, args.out)
    print(f"{args.run}: {', '.join(str(p) for p in written)}")
    return 0


def parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for the scripts and tests)."""
    top = argparse.ArgumentParser(
        prog="decpomdp-pso-report",
        description="Figures, tables and reports from decpomdp-pso's result files.",
    )
    sub = top.add_subparsers(dest="command", required=True)
    figures = sub.add_parser(
        "figures", help="figures and summary tables of run or multirun directories"
    )
    figures.add_argument(
        "dirs",
        nargs="*",
        type=Path,
        help="run or multirun directories (default: the newest results under "
        "--output-root, a run or a multirun)",
    )
    figures.add_argument(
        "--out", type=Path, help="output directory (default DIR/figures)"
    )
    figures.add_argument("--output-root", type=Path, default=Path("outputs"))
    figures.set_defaults(func=_figures)
    sweep = sub.add_parser("sweep", help="write a multirun's trials as one sweep.csv")
    sweep.add_argument("dir", type=Path)
    sweep.add_argument("--out", type=Path, help="default DIR/sweep.csv")
    sweep.set_defaults(func=_sweep)
    paper = sub.add_parser("paper", help="the reproduction report of paper studies")
    paper.add_argument("--study", action="append", required=True, metavar="PROBLEM=DIR")
    paper.add_argument("--out", type=Path, default=Path("reports/paper"))
    paper.set_defaults(func=_paper)
    bench = sub.add_parser(
        "benchmarks", help="the bundled .dpomdp benchmarks: sizes and published optima"
    )
    bench.add_argument("--csv", action="store_true", help="CSV instead of markdown")
    bench.set_defaults(func=_benchmarks)
    zoo = sub.add_parser(
        "pettingzoo",
        help="a problem=pettingzoo run's baselines on its held-out seeds "
        "(baselines.csv) and its best policy's episode (episode.csv and figure)",
    )
    zoo.add_argument("run", type=Path, help="the run directory")
    zoo.add_argument("--out", type=Path, help="figure directory (default RUN/figures)")
    zoo.set_defaults(func=_pettingzoo)
    return top


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; returns the exit status (2 on a results error)."""
    blank = blank_argument(sys.argv[1:] if argv is None else argv)
    if blank:
        print(f"error: {blank}", file=sys.stderr)
        return 2
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except ResultsError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
