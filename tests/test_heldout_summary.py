"""A run scored on held-out episodes (problem=pettingzoo) leads its summary, and
summary.md, with the held-out return beside the baselines on the same seeds."""

import numpy as np
import pandas as pd
from hydra import compose, initialize_config_module

from pso_decpomdp.experiment.cli import run
from pso_decpomdp.problems import spread_heuristic
from pso_decpomdp.problems.pettingzoo import PettingZoo
from pso_decpomdp.report.build import summary_markdown
from pso_decpomdp.report.stats import summarize


def test_a_pettingzoo_run_leads_with_the_heldout_return_and_baselines(
        tmp_path, capsys):
    with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
        cfg = compose("config", overrides=[
            "problem=pettingzoo", "trials=2", "iterations=2", "n_particles=3",
            "problem.n_episodes=2", "problem.heldout_episodes=3", "quiet=true"])
    run(cfg, tmp_path)
    lines = capsys.readouterr().out.splitlines()
    heldout = pd.read_csv(tmp_path / "trials.csv")["heldout_fitness"].to_numpy()
    assert lines[0].startswith(
        "held-out return of each trial's best policy (3 fresh episodes per trial, "
        f"unbiased), 2 trials: mean {heldout.mean():.4g} ± "
        f"{heldout.std(ddof=1):.3g} (std, ddof 1)")
    problem = PettingZoo(n_episodes=2, heldout_episodes=3)
    actor = spread_heuristic.heuristic_actor(3, False)
    heuristic = np.mean([problem.returns(actor, problem.heldout_seeds(0, t)).mean()
                         for t in (0, 1)])
    assert lines[1].startswith("  on the same seeds: random actions ")
    assert lines[1].endswith(f", heuristic {heuristic:.4g}")
    assert lines[2] == ("the search's own estimate (best of many noisy estimates, "
                        "biased upwards) of 2 of 2 trials:")
    # The same numbers in baselines.csv, which the leaderboard reads beside trials.csv
    table = pd.read_csv(tmp_path / "baselines.csv")
    policies = table.baseline.nunique()  # pso, random actions, no-op, heuristic
    assert sorted(table.seed) == ["0/0"] * policies + ["0/1"] * policies  # own seeds
    assert table[table.baseline == "pso"].heldout_fitness.tolist() == heldout.tolist()
    mean = table[table.baseline == "heuristic"].heldout_fitness.mean()
    assert lines[1].endswith(f", heuristic {mean:.4g}") and mean == heuristic


def test_summary_md_puts_heldout_returns_and_baselines_before_the_biased_table():
    trials = pd.DataFrame({"problem": "zoo", "label": "pso", "best_fitness":
                           [-50.0, -60.0], "heldout_fitness": [-80.0, -70.0]})
    baselines = pd.DataFrame({
        "trial": [0, 1, 0, 1, 0, 1], "seed": 0,
        "baseline": ["pso", "pso", "random actions", "random actions", "heuristic",
                     "heuristic"],
        "heldout_fitness": [-80.0, -70.0, -79.0, -81.0, -25.0, -27.0]})
    text = summary_markdown(summarize(trials), pd.DataFrame(), baselines)
    held, biased = text.index("Held-out return"), text.index("biased upwards)")
    assert held < biased
    assert "| zoo | pso | 2 | -75 | 7.071 |" in text  # ddof 1: std of -80, -70
    assert "| zoo | random actions | 2 | -80 | 1.414 |" in text
    assert "| zoo | heuristic | 2 | -26 | 1.414 |" in text
    assert "share_144" not in text
