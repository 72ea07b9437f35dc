"""Progress a person sees on one long trial, and the benchmark listing's headers."""

from typing import ClassVar

import pandas as pd
import pytest
import tqdm.auto

from pso_decpomdp.benchmarks import catalog, instances
from pso_decpomdp.dpomdp.parser import load_dpomdp, read_header
from pso_decpomdp.experiment import runner
from pso_decpomdp.optimizers.pso import PSO
from pso_decpomdp.policies.mlp import MLPPolicy
from pso_decpomdp.problems.tiger import PaperTiger


@pytest.mark.parametrize("name", sorted(instances()))
def test_a_header_says_what_the_whole_model_says(name):
    path = instances()[name]
    header, model = read_header(path), load_dpomdp(path)
    assert len(header.agent_names) == model.n_agents
    assert len(header.state_names) == model.n_states
    assert tuple(map(len, header.action_names)) == tuple(model.n_actions)
    assert tuple(map(len, header.observation_names)) == tuple(model.n_observations)
    assert header.discount == model.discount
    assert (header.start == model.start).all()


def test_the_benchmark_listing_equals_one_built_from_whole_models():
    rows = []
    for name, path in instances().items():  # the reference: every model parsed
        model = load_dpomdp(path)
        rows.append((name, model.n_agents, model.n_states,
                     ",".join(map(str, model.n_actions)),
                     ",".join(map(str, model.n_observations)), model.discount))
    table = catalog.benchmark_table()
    reference = pd.DataFrame(rows, columns=list(table.columns[:6]))
    pd.testing.assert_frame_equal(table.iloc[:, :6], reference)


class _Recorder:
    """tqdm's interface as the runner uses it, recording what it is told."""

    made: ClassVar[list] = []

    def __init__(self, total=None, **kwargs):
        self.total, self.n, self.postfixes = total, 0, []
        _Recorder.made.append(self)

    def update(self, n):
        self.n += n

    def set_postfix_str(self, text, refresh=True):
        self.postfixes.append(text)

    def close(self):
        pass


def test_one_trial_gets_a_bar_per_evaluated_policy_with_the_best_so_far(monkeypatch):
    monkeypatch.setattr(tqdm.auto, "tqdm", _Recorder)
    problem = PaperTiger()
    policy = MLPPolicy.for_problem(problem, hidden=3)
    results = list(runner.run_trials(problem, policy, PSO(n_particles=7),
                                     trial_ids=[0], evaluations=30, seed=0))
    (bar,) = _Recorder.made[-1:]
    assert bar.total == 30 and bar.n == 30
    # One update per batch (7, 7, 7, 7, 2), each with the trial and its best so far.
    assert len(bar.postfixes) == 5
    best = results[0].history["best_so_far"].tolist()
    assert bar.postfixes == [f"trial 1/1, best so far {b:.6g}" for b in best]
