"""Write a leaderboard study's report: CSVs, figures and README.md.

``write_leaderboard(root, out)`` loads ``<root>`` (``results.load_leaderboard``),
computes the tables and writes into ``out``:

- results.csv: one row per trial with abs_gap, rel_gap, reached (failed trials kept);
- summary.csv: per (cell, budget, searcher) the statistics, the test against the
  cell's best searcher and the normalized score; headline.csv; excluded.csv;
- leaderboard_heatmap, leaderboard_profile, leaderboard_anytime_<budget> (PNG + PDF);
- README.md: settings, tuned values, the headline and one table per budget.
"""

from __future__ import annotations

import os
from datetime import UTC, datetime
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from pso_decpomdp.report import style
from pso_decpomdp.report.leaderboard import figures
from pso_decpomdp.report.leaderboard.goal import (
    goal_cells,
    goal_counts,
    goal_table,
    stuck_trials,
)
from pso_decpomdp.report.leaderboard.results import Leaderboard, load_leaderboard
from pso_decpomdp.report.leaderboard.tables import (
    ALPHA,
    BASELINE,
    best_and_tests,
    cell_summary,
    equal_time,
    equal_time_headline,
    headline,
    heldout_table,
    normalized_scores,
)
from pso_decpomdp.report.markers import LEADERBOARD_HEADLINE, LEADERBOARD_SUMMARY
from pso_decpomdp.report.stats import markdown_table
from pso_decpomdp.rundir.io import atomic_write_csv

HEATMAP = "leaderboard_heatmap"


def _num(value: float, digits: int = 4) -> str:
    if value is None or not np.isfinite(value):
        return "–"
    return f"{value:.{digits}g}" if abs(value) >= 1e-3 or value == 0 else f"{value:.2e}"


def _share(value: float) -> str:
    return "–" if not np.isfinite(value) else f"{100 * value:.0f}%"


def _merged(summary, tests, scores) -> pd.DataFrame:
    keys = ["cell", "budget", "searcher"]
    return summary.merge(tests, on=keys, how="left").merge(scores, on=keys, how="left")


def summary_table(board: Leaderboard) -> pd.DataFrame:
    """Per (cell, budget, searcher): the statistics, the test against the cell's best
    searcher and the normalized score (what the figures draw)."""
    summary = cell_summary(board.trials)
    return _merged(summary, best_and_tests(board.trials, summary),
                   normalized_scores(summary))


def tables(board: Leaderboard) -> dict[str, pd.DataFrame]:
    """summary (statistics + tests + scores) and headline of ``board``."""
    summary = cell_summary(board.trials)
    tests = best_and_tests(board.trials, summary)
    scores = normalized_scores(summary)
    merged = _merged(summary, tests, scores)
    view = equal_time(summary)
    goal = goal_table(board, merged)
    return {
        "goal": goal,
        "goal_counts": goal_counts(goal, len(goal_cells(board))),
        "stuck": stuck_trials(board),
        "summary": merged,
        "headline": headline(summary, tests, scores),
        "scores": scores,
        "stats": summary,
        "equal_time": view,
        "equal_time_headline": equal_time_headline(view),
        "heldout": heldout_table(board.trials, board.baselines),
    }


def budget_table(summary: pd.DataFrame, budget: int, tuning: set[str]) -> str:
    """Markdown: per cell and searcher the statistics, the best searcher in bold."""
    part = summary[summary["budget"] == budget]
    lines = [
        (
            "| cell | optimum | searcher | mean ± std | median | best | at optimum | "
            "s / trial | p vs best |"
        ),
        "|---|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for cell, rows in part.groupby("cell", sort=False):
        first = True
        for r in rows.itertuples(index=False):
            best = bool(r.is_best) or bool(r.tied_best)
            mean = (
                f"{_num(r.mean)} ± {_num(r.std, 2)}" if r.n_trials > 1 else _num(r.mean)
            )
            cells = [mean, _num(r.median), _num(r.best), _share(r.share_at_optimum)]
            if best:
                cells = [f"**{c}**" for c in cells]
            failed = f" ({r.n_failed} failed)" if r.n_failed else ""
            p = (
                "best"
                if r.is_best
                else (
                    f"{r.p_value:.2g}" + ("" if r.differs else " (n.s.)")
                    if np.isfinite(r.p_value)
                    else "–"
                )
            )
            name = cell + (" †" if cell in tuning else "")
            lines.append(
                f"| {name if first else ''} | {_num(r.optimum, 7) if first else ''} | "
                f"{figures.searcher_name(r.searcher)}{failed} | {' | '.join(cells)} | "
                f"{r.wall_time_s:.2f} | {p} |"
            )
            first = False
    return "\n".join(lines) + "\n"


def headline_markdown(head: pd.DataFrame) -> str:
    frame = head.assign(
        searcher=head["searcher"].map(figures.searcher_name),
        budget=head["budget"].map(lambda b: f"{b:,}"),
    ).rename(
        columns={
            "best_on": "best on (ties too)", "sole_best_on": "sole best on",
            "median_at_optimum": "median at optimum",
            "failed_trials": "failed trials", "mean_score": "mean normalized score",
            "median_rel_gap": "median relative gap",
        }
    )
    return markdown_table(frame)


def largest_gaps(summary: pd.DataFrame, budget: int, n: int = 5) -> pd.DataFrame:
    """Cells where even the best trial of any searcher misses the optimum, worst
    first."""
    part = summary[(summary["budget"] == budget) & summary["optimum"].notna()]
    rows = []
    for cell, rows_ in part.groupby("cell", sort=False):
        top = rows_.loc[rows_["best"].idxmax()] if rows_["best"].notna().any() else None
        if top is None:
            continue
        gap = (top["optimum"] - top["best"]) / max(abs(top["optimum"]), 1.0)
        if gap > 1e-6:
            rows.append(
                {
                    "cell": cell,
                    "optimum": top["optimum"],
                    "best found": top["best"],
                    "by": figures.searcher_name(top["searcher"]),
                    "relative gap": gap,
                }
            )
    frame = pd.DataFrame(
        rows, columns=["cell", "optimum", "best found", "by", "relative gap"]
    )
    return frame.sort_values("relative gap", ascending=False).head(n)


def equal_time_markdown(head: pd.DataFrame) -> str:
    """The equal-time headline (equal_time.csv has every cell)."""
    text = (
        "Evaluated policies are not an equal cost: DP-JESP's unit is a best "
        "response, and the memetic search polishes with best responses the count "
        "does not see. Here every searcher gets the same wall seconds per trial (one "
        "core each): its largest budget whose mean time per trial fits the limit. "
        "Best on: the highest median within the limit (ties count for each); at "
        "optimum: cells where that median reaches the published optimum. Per cell: "
        "equal_time.csv.\n\n"
    )
    if head.empty:
        return text + "No finished trials.\n"
    shown = head.assign(searcher=head["searcher"].map(figures.searcher_name))
    return text + markdown_table(shown)


def goal_markdown(goal: pd.DataFrame, counts: pd.DataFrame, n_cells: int) -> str:
    """The goal table: per cell, each searcher's share of trials at the optimum
    (bold where the median trial is there, with the median's gap where not)."""
    if goal.empty:
        return "No finite cell with a published optimum.\n"
    names = {
        r.searcher: f"{figures.searcher_name(r.searcher)} ({_budget(r.budget)})"
        for r in counts.itertuples(index=False)
    }
    order = list(counts["searcher"])
    lines = [
        "| cell | optimum | " + " | ".join(names[s] for s in order) + " |",
        "|---|---:|" + "---:|" * len(order),
    ]
    for cell, part in goal.groupby("cell", sort=False):
        by = {r.searcher: r for r in part.itertuples(index=False)}
        bound = part["optimum_kind"].iloc[0] == "upper_bound"
        row = [cell, ("≤ " if bound else "") + _num(part["optimum"].iloc[0], 7)]
        for s in order:
            r = by.get(s)
            if r is None:
                row.append("")
            elif r.median_at_optimum:
                row.append(f"**{_share(r.share_at_optimum)}**")
            else:
                gap = _num(r.gap_of_median, 3)
                row.append(f"{_share(r.share_at_optimum)} (−{gap})")
        lines.append("| " + " | ".join(row) + " |")
    total = ["**median at the optimum**", f"of {n_cells}"] + [
        f"**{int(counts.set_index('searcher').loc[s, 'median_at_optimum'])}**"
        for s in order
    ]
    lines.append("| " + " | ".join(total) + " |")
    best = counts.iloc[0]
    blind = counts[~counts["uses_model"]]
    text = (
        f"Share of trials at the published optimum on the {n_cells} finite cells "
        "(≤: no optimum is published, the reference is the upper bound computed "
        "from the model, which a trial reaches only where the bound is tight), "
        "each searcher at its largest budget (evaluated policies; DP-JESP: best "
        "responses); bold: the median trial is at the optimum; in brackets the "
        "median's gap where it is not. Best single method: "
        f"{figures.searcher_name(best.searcher)}, {best.median_at_optimum} of "
        f"{n_cells}"
    )
    if not blind.empty:
        b = blind.iloc[0]
        text += (
            "; best black-box searcher (no model): "
            f"{figures.searcher_name(b.searcher)}, {b.median_at_optimum} of {n_cells}"
        )
    return text + ".\n\n" + "\n".join(lines) + "\n"


def _budget(budget: int) -> str:
    return f"{budget / 1000:g}k" if budget >= 1000 else str(budget)


def stuck_markdown(stuck: pd.DataFrame, budgets: list[int]) -> str:
    """Trials at the largest budget that missed the optimum and whether they were
    still at their value of the previous budget (and how often they restarted)."""
    if len(budgets) < 2:
        return "One budget only.\n"
    last, before = budgets[-1], budgets[-2]
    text = (
        f"Trials at {last:,} evaluations that missed the optimum, with their best "
        f"at {before:,} evaluations (the same trial: same seed). Stuck: no better "
        f"after {before:,}; restarts: fresh starts after {before:,} (a stuck trial "
        "with restarts converged again and again at or below its value; one with "
        "none never met its convergence test). Every row: stuck.csv.\n\n"
    )
    if stuck.empty:
        return text + "None: every trial reached the optimum.\n"
    flags = stuck.assign(no_restart=stuck["stuck"] & (stuck["restarts"] == 0))
    per = (
        flags.groupby("searcher", sort=False)
        .agg(missed=("trial", "size"), stuck=("stuck", "sum"),
             no_restart=("no_restart", "sum"))
        .reset_index()
        .rename(columns={"no_restart": "stuck, no restart"})
    )
    per["searcher"] = per["searcher"].map(figures.searcher_name)
    return text + markdown_table(per)


def summary_markdown(board: Leaderboard, result: dict[str, pd.DataFrame]) -> str:
    """The summary on the leaderboard's docs page: headline and largest gaps."""
    identity = board.plan["identity"]
    n_cells = len(board.cells)
    text = (
        f"{n_cells} cells, {len(board.searchers)} searchers, "
        f"{identity['trials']} trials per cell and budget, budgets "
        f"{' and '.join(f'{b:,}' for b in board.budgets)} evaluated policies per "
        "trial. Best on: cells where the searcher has the highest mean (ties, e.g. "
        "everyone at the optimum, count for each; sole best: alone). Normalized "
        "score: 0 = random search's mean, 1 = the optimum.\n\n"
    )
    text += headline_markdown(result["headline"])
    gaps = largest_gaps(result["summary"], max(board.budgets))
    if not gaps.empty:
        text += (
            f"\nLargest remaining gaps at {max(board.budgets):,} evaluations (the best "
            "trial of any searcher):\n\n" + markdown_table(gaps)
        )
    return text


def settings_markdown(board: Leaderboard) -> str:
    plan = board.plan
    identity = plan["identity"]
    rule = plan.get("finite_rule", {})
    lines = [
        (
            f"- Study `{identity['name']}` (version {identity['version']}), seed "
            f"{identity['seed']}, {identity['trials']} trials per (cell, searcher, "
            "budget), "
            f"budgets {', '.join(f'{b:,}' for b in board.budgets)} evaluated policies "
            "per "
            "trial (iterations = budget // population)."
        ),
        (
            f"- Finite cells: bundled benchmarks {rule.get('instances')} at horizons "
            f"{rule.get('horizons')} whose dense exact evaluation costs at most "
            f"{rule.get('max_work', 0):,} multiply-adds per joint policy "
            "(|S|² JO (1 + JO + … + JO^(h−2))), with a published optimum."
        ),
    ]
    for name, s in plan["searchers"].items():
        tuned = s.get("tuned") or {}
        values = (
            ", ".join(f"{k}={v}" for k, v in tuned.items()) or "defaults (not tuned)"
        )
        lines.append(
            f"- **{figures.searcher_name(name)}**: optimizer={s['optimizer']}, "
            f"policy={s['policy']}, {s['population']} candidates per iteration; "
            f"{values}."
        )
        for line in s.get("tuned_provenance") or []:
            text = f"`{line}`" if line.startswith("python ") else line
            lines.append(f"  - {text}")
    tuning = plan.get("tuning_cells") or []
    if tuning:
        lines.append(
            f"- Tuned values were fitted on the cells marked † ({', '.join(tuning)}); "
            "every other cell is out of sample."
        )
    return "\n".join(lines) + "\n"


def write_leaderboard(
    root: Path, out: Path, took: str = "", command: str | None = None,
    label: str | None = None,
) -> list[Path]:
    """Every table, figure and README.md of the study in ``root`` into ``out``;
    ``took`` says how long the study's runs took (e.g. "16.1 min"), ``label`` how
    the report names ``root`` (default: as given)."""
    board = load_leaderboard(root)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = tables(board)
    written = []
    for name, frame in (
        ("results", board.trials),
        ("summary", result["summary"]),
        ("headline", result["headline"]),
        ("equal_time", result["equal_time"]),
        ("goal", result["goal"]),
        ("stuck", result["stuck"]),
        ("heldout", result["heldout"]),
        ("excluded", pd.DataFrame(board.plan["excluded"],
                                  columns=["searcher", "budget", "cell", "reason"])),
    ):
        atomic_write_csv(frame, out / f"{name}.csv")
        written.append(out / f"{name}.csv")
    with plt.rc_context(style.RC):  # savefig.bbox = tight: nothing is cut off
        # One heat map per budget (the largest is the README's HEATMAP).
        for budget in board.budgets:
            stem = HEATMAP if budget == max(board.budgets) else f"{HEATMAP}_{budget}"
            written += style.save(
                figures.plot_heatmap(board, result["summary"], budget), out, stem)
        written += style.save(figures.plot_profile(board, result["summary"]), out,
                              "leaderboard_profile")
        for budget in board.budgets:
            stem = f"leaderboard_anytime_{budget}"
            written += style.save(
                figures.plot_anytime(board, result["summary"], budget), out, stem)
    tuning = set(board.plan.get("tuning_cells") or [])
    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    took = f" The study took {took}." if took else ""
    parts = [
        "# The benchmark leaderboard\n",
        (f"Written by `make leaderboard` on {stamp} on a machine with {os.cpu_count()} "
         f"cores, from the CSVs under `{label or root}` only.{took}\n"),
    ]
    if command:
        parts.append(f"Command: `{command}`\n")
    parts += ["## Settings\n", settings_markdown(board), "## Headline\n",
              summary_markdown(board, result)]
    parts.append(f"![Gap of the mean to the optimum per cell and searcher at the "
                 f"largest budget (colour, log scale); each square: the gap and the "
                 f"normalized score]({HEATMAP}.png)\n")
    others = [b for b in board.budgets if b != max(board.budgets)]
    if others:
        parts.append("The heat maps at the other budgets: " + ", ".join(
            f"[{b:,}]({HEATMAP}_{b}.png)" for b in others) + ".\n")
    n_goal = len(goal_cells(board))
    parts += ["## The goal: the optimum on every finite cell\n",
              goal_markdown(result["goal"], result["goal_counts"], n_goal),
              "## Trials that stopped improving\n",
              stuck_markdown(result["stuck"], board.budgets)]
    if not result["heldout"].empty:
        parts += ["## Held-out returns (PettingZoo cells)\n",
                  heldout_markdown(result["heldout"])]
    parts += ["## Equal time\n", equal_time_markdown(result["equal_time_headline"])]
    parts.append("![Performance profile](leaderboard_profile.png)\n")
    for budget in board.budgets:
        parts.append(
            f"## {budget:,} evaluated policies per trial\n\n"
            "Mean ± sample std, median and best of the final value over finished "
            "trials; at optimum: share of trials within 1e-6 relative; s / trial: "
            "mean wall time. Bold: the best searcher (highest mean, then median; ties "
            f"bold too). p vs best: two-sided Mann-Whitney U of the best searcher "
            f"against this one (n.s.: p ≥ {ALPHA}). † a tuning cell.\n"
        )
        parts.append(budget_table(result["summary"], budget, tuning))
        solved = figures.solved_cells(result["summary"], budget)
        parts.append(
            f"![Anytime curves at {budget:,}](leaderboard_anytime_{budget}.png)\n\n"
            "Anytime curves: best so far against evaluated policies, median and "
            "25–75% band over trials. Left out, because every searcher's median "
            f"reaches the optimum: {', '.join(solved) or 'none'}.\n"
        )
    failed = board.trials[board.trials["status"] != "ok"]
    parts.append("## Failed trials\n")
    if failed.empty:
        parts.append("None.\n")
    else:
        parts.append(markdown_table(failed[["cell", "budget", "searcher", "trial",
                                            "error"]]))
    parts.append("## Not run (declared rules)\n")
    excluded = pd.DataFrame(board.plan["excluded"])
    if excluded.empty:
        parts.append("Every searcher ran on every cell.\n")
    else:
        grouped = excluded.groupby(["searcher", "budget"], sort=False)["cell"].apply(
            lambda cells: ", ".join(cells))
        for (searcher, budget), cells in grouped.items():
            reasons = excluded[(excluded["searcher"] == searcher)
                               & (excluded["budget"] == budget)]["reason"]
            kinds = sorted({r.split(":")[0] for r in reasons})
            parts.append(f"- {figures.searcher_name(searcher)} at {budget:,} "
                         f"({'; '.join(kinds)}): {cells}")
        parts.append("")
    parts.append(
        f"Normalized score = (mean − {BASELINE} search's mean) / (optimum − "
        f"{BASELINE} search's mean); where {BASELINE} search is already at the "
        "optimum the heat map says opt (this searcher too) or – (not this one). "
        "Navigation's reference values are upper bounds (the start "
        "distance), not attained optima.\n"
    )
    readme = out / "README.md"
    readme.write_text("\n".join(parts))
    written.append(readme)
    return written


def heldout_markdown(heldout: pd.DataFrame) -> str:
    """The held-out cells' table: what every other table ranks them by."""
    rows = [
        ("These cells are ranked by the held-out return: each trial's best policy "
         "on fresh episodes the search never saw. The search's own estimate (the "
         "best of many noisy few-episode estimates) is biased upwards and shown for "
         "comparison only; random actions and the heuristic ran on the same seeds.\n"),
        ("| cell | budget | searcher | trials | held-out return (mean ± std) | "
         "search estimate (biased) | random actions | heuristic |"),
        "|---|---:|---|---:|---:|---:|---:|---:|",
    ]
    for r in heldout.itertuples(index=False):
        spread = f" ± {_num(r.heldout_std, 3)}" if np.isfinite(r.heldout_std) else ""
        rows.append(
            f"| {r.cell} | {r.budget:,} | {figures.searcher_name(r.searcher)} | "
            f"{r.n_trials} | {_num(r.heldout_mean)}{spread} | {_num(r.search_mean)} "
            f"| {_num(r.random_actions)} | {_num(r.heuristic)} |")
    return "\n".join(rows) + "\n"


def readme_headline(board: Leaderboard, result: dict[str, pd.DataFrame]) -> str:
    """The README's few lines: each searcher at the study's largest budget."""
    budget = max(board.budgets)
    head = result["headline"]
    head = head[head["budget"] == budget]
    frame = pd.DataFrame({
        "searcher": head["searcher"].map(figures.searcher_name),
        "cells": head["cells"],
        "best on (ties too)": head["best_on"],
        "median trial at the optimum": head["median_at_optimum"],
        "mean normalized score": head["mean_score"],
    })
    n_goal = len(goal_cells(board))
    return (
        f"{len(board.cells)} cells, {board.plan['identity']['trials']} trials per "
        f"cell, {budget:,} evaluated policies per trial; normalized score: 0 = random "
        "search's mean, 1 = the optimum.\n\n" + markdown_table(frame)
        + "\n**The goal table.** "
        + goal_markdown(result["goal"], result["goal_counts"], n_goal)
    )


def update_summary(root: Path, text: str) -> bool:
    """Rewrite the summary on the leaderboard's docs page; False if it has no block."""
    return LEADERBOARD_SUMMARY.write(root, text)


def update_headline(root: Path, text: str) -> bool:
    """Rewrite the README's leaderboard headline; False if it has no block."""
    return LEADERBOARD_HEADLINE.write(root, text)
