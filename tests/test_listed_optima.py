"""A listed optimum the project leaves out, and the evidence for leaving it out.

masplan.org's GridSmall h = 8 value (5.2319) is below a controller's exact value;
docs/problems/dpomdp.md ("A listed value left out") says why the entry is not used.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.bounds import upper_bound
from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.policies.layered import LayeredPolicy

CONTROLLER = Path(__file__).parent / "data" / "GridSmall_h8_layered.csv"
VALUE = 5.252422443  # exact value of that controller (9 decimals)
MASPLAN = 5.2319     # masplan.org's listed optimum, left out


@pytest.fixture(scope="module")
def gridsmall():
    m = load_dpomdp(benchmarks.instance_path("GridSmall"))
    params = np.loadtxt(CONTROLLER, delimiter=",", ndmin=2)
    policy = LayeredPolicy(m.n_actions, m.n_observations, layers=8, width=5)
    assert params.shape == (1, policy.n_params)
    return m, policy, params


def deterministic_value(m, acts, moves, horizon):
    """Plain loops: V_t(s, q1, q2) backwards over a deterministic layered controller
    (acts[i][t, q], moves[i][t, q, o]); independent of the package's evaluators."""
    T = m.dense_T()
    S, (O1, O2) = m.n_states, m.n_observations
    width = acts[0].shape[1]
    V = np.zeros((S, width, width))
    for t in reversed(range(horizon)):
        new = np.zeros_like(V)
        for q1 in range(width):
            for q2 in range(width):
                ja = m.joint_action((int(acts[0][t, q1]), int(acts[1][t, q2])))
                for s in range(S):
                    v = m.R[s, ja]
                    for s2 in range(S):
                        for o1 in range(O1):
                            for o2 in range(O2):
                                jo = m.joint_observation((o1, o2))
                                p = T[ja, s, s2] * m.O[ja, s2, jo]
                                if p and t + 1 < horizon:
                                    n1, n2 = moves[0][t, q1, o1], moves[1][t, q2, o2]
                                    v += p * V[s2, n1, n2]
                    new[s, q1, q2] = v
        V = new
    return float(m.start @ V[:, 0, 0])


def test_three_evaluators_agree_on_the_controller_above_the_listed_value(gridsmall):
    m, policy, params = gridsmall
    layered = LayeredEvaluator(m, 8, 1.0).values(*policy.decode(params))[0]
    c = policy.controllers(params)
    chain = FSCEvaluator(m, 8, 1.0).exact(c)[0]
    L, M = 8, 5
    acts, moves, offset = [], [], 0
    for o in m.n_observations:  # the policy=layered layout (policies/layered.py)
        acts.append(params[0, offset:offset + L * M].astype(int).reshape(L, M))
        offset += L * M
        moves.append(params[0, offset:offset + L * M * o].astype(int).reshape(L, M, o))
        offset += L * M * o
    loops = deterministic_value(m, acts, moves, 8)
    for value in (layered, chain, loops):
        assert value == pytest.approx(VALUE, abs=1e-9)
    assert VALUE > MASPLAN
    assert VALUE <= upper_bound(m, 8, 1.0).value


def test_the_listed_value_is_not_used_as_an_optimum():
    assert benchmarks.optimum("GridSmall", 8, 1.0) is None
    assert benchmarks.optimum("GridSmall", 7, 1.0).value == 4.4657


def test_masplans_rounded_values_allow_half_their_last_digit():
    """masplan prints Dec-Tiger h = 8 as 12.217; bounded_dp's controller is worth
    12.2172635 there. Within half the last printed digit it is not above the optimum,
    beyond it it is; MADP's 6-decimal values keep the 1e-6 rule."""
    h8 = benchmarks.optimum("dectiger", 8)
    assert h8.value == 12.217 and h8.rounding == pytest.approx(5e-4)
    assert not benchmarks.exceeds_optimum(12.2172635, h8.value)
    assert benchmarks.exceeds_optimum(12.2176, h8.value)
    h5 = benchmarks.optimum("dectiger", 5)
    assert h5.rounding == 0.0
    assert benchmarks.exceeds_optimum(h5.value + 1e-4, h5.value)
    assert not benchmarks.exceeds_optimum(h5.value + 1e-6, h5.value)


def test_a_stored_trial_at_a_rounded_optimum_loads(tmp_path):
    """The runner writes fitness_bound = 12.217 beside 12.2172635; a reader of
    trials.csv must accept what the runner wrote (and still refuse 12.22)."""
    import pandas as pd

    from pso_decpomdp.report.loading import ResultsError, _check_trials

    frame = pd.DataFrame({"trial": [0], "status": ["ok"],
                          "best_fitness": [12.2172635], "fitness_bound": [12.217]})
    _check_trials(tmp_path / "trials.csv", frame)
    frame["best_fitness"] = [12.22]
    with pytest.raises(ResultsError, match="above the most"):
        _check_trials(tmp_path / "trials.csv", frame)
