"""What a reader reads off the figures: a numeric fitness axis, labelled axes."""

import numpy as np
import pandas as pd
from report_synthetic import navigation_multirun

from pso_decpomdp.report.histograms import plot_histograms
from pso_decpomdp.report.loading import load_run
from pso_decpomdp.report.paths import plot_paths


def test_the_histogram_puts_each_value_at_its_place_on_a_numeric_axis():
    values = [-240.0, 34.0, 34.0, 56.0, 144.0]
    trials = pd.DataFrame({"label": "pso", "best_fitness": values})
    fig = plot_histograms(trials, "tiger")
    (ax,) = fig.axes
    bars = {round(p.get_x() + p.get_width() / 2, 6): p.get_height()
            for p in ax.patches if p.get_height() > 0}
    assert bars == {-240.0: 1, 34.0: 2, 56.0: 1, 144.0: 1}
    # Ticks at the values: -240 sits 274 from 34 on the axis, not one slot away.
    assert {-240.0, 34.0, 56.0, 144.0} <= set(np.round(ax.get_xticks(), 6))
    assert fig._suptitle.get_text() == "Tiger: trials per final best fitness (counts)"
    assert ax.get_ylabel() == "trials"


def test_the_paths_have_axis_labels_in_world_units(tmp_path):
    run = load_run(navigation_multirun(tmp_path / "nav"))
    fig = plot_paths(run.paths, run.trials, run.iterations, run.layout, "navigation",
                     "pso")
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert {ax.get_xlabel() for ax in shown[-2:]} == {"x (world units)"}
    assert shown[0].get_ylabel() == "y (world units)"
    assert "fitness: distance gained" in fig._suptitle.get_text()


def test_learning_curves_count_evaluated_policies_as_the_budget_does():
    from pso_decpomdp.report.figures import plot_learning_curves

    iterations = pd.DataFrame({
        "label": "pso", "trial": [0, 0, 1, 1], "iteration": [0, 1, 0, 1],
        "n_evaluations": [40, 80, 40, 80], "best_so_far": [1.0, 2.0, 1.5, 3.0]})
    ax = plot_learning_curves(iterations, "tiger").axes[0]
    assert ax.get_xlabel() == "evaluated policies"
    median = ax.get_lines()[0]
    assert list(median.get_xdata()) == [40, 80]
    assert list(median.get_ydata()) == [1.25, 2.5]
