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
