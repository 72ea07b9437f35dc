"""Exact and Monte-Carlo evaluation against the readable references; known optima.

Every fast path (the compiled walks, the numpy paths they replaced, the depth-first
baseline) is checked against dpomdp/evaluation/reference.py on random policies of every
bundled benchmark.
"""

from __future__ import annotations

from functools import cache
from itertools import product

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation import evaluator as evaluation
from pso_decpomdp.dpomdp.evaluation.depth_first import depth_first_values
from pso_decpomdp.dpomdp.evaluation.evaluator import Evaluator
from pso_decpomdp.dpomdp.evaluation.exact import exact_values
from pso_decpomdp.dpomdp.evaluation.reference import (
    history_index,
    joint_policy_value_reference,
    simulate_reference,
)
from pso_decpomdp.dpomdp.histories import histories, history_count, history_inputs
from pso_decpomdp.dpomdp.parser import load_dpomdp

BENCHMARKS = benchmarks.directory()


@cache
def model(name: str):
    return load_dpomdp(BENCHMARKS / f"{name}.dpomdp")


def random_tables(m, horizon, n, rng):
    return [
        rng.integers(0, a, (n, history_count(o, horizon)))
        for a, o in zip(m.n_actions, m.n_observations)
    ]


def all_joint_tables(m, horizon, block=64):
    """Every joint policy of two agents, ``block`` tables of agent 0 at a time."""
    singles = [
        np.array(list(product(range(a), repeat=history_count(o, horizon))))
        for a, o in zip(m.n_actions, m.n_observations)
    ]
    n1 = len(singles[1])
    for lo in range(0, len(singles[0]), block):
        first = singles[0][lo : lo + block]
        yield [np.repeat(first, n1, axis=0), np.tile(singles[1], (len(first), 1))]


def test_history_order_matches_reference_index():
    for n_obs in (2, 3):
        for i, h in enumerate(histories(n_obs, 4)):
            assert history_index(n_obs, h) == i


def test_history_inputs_code_and_onehot():
    code = history_inputs((2, 2), 3, "code")[0]
    # (), (0,), (1,), (0,0), (0,1), (1,0), (1,1); one slot per step, -1/+1, 0 unseen
    assert code.tolist()[:4] == [[0, 0, 0], [-1, 0, 0], [1, 0, 0], [-1, -1, 0]]
    onehot = history_inputs((3, 3), 2, "onehot")[1]
    assert onehot.shape == (4, 6) and onehot[2].tolist() == [0, 1, 0, 0, 0, 0]


def horizons_to_check(name: str) -> list[int]:
    """Horizons 1-3 of a benchmark, as far as the reference recursion is quick."""
    m = model(name)
    return [
        h
        for h in (1, 2, 3)
        if m.n_states * m.n_joint_observations ** (h - 1) <= 9000
        and (h < 3 or m.n_joint_observations**2 * m.n_states <= 2500)
    ]


EVERY_BENCHMARK = [
    (name, h) for name in benchmarks.instances() for h in horizons_to_check(name)
]


def with_shared_prefixes(tables, rng):
    """Add copies of some particles and particles that share only agent 0's table,
    so the grouped walk's shared classes are exercised."""
    n = len(tables[0])
    copies = [t[: n // 3] for t in tables]
    mixed = [tables[0][: n // 3]] + [
        t[rng.permutation(n)[: n // 3]] for t in tables[1:]
    ]
    return [np.concatenate(parts) for parts in zip(tables, copies, mixed)]


@pytest.mark.parametrize("name, horizon", EVERY_BENCHMARK)
def test_every_fast_path_equals_the_recursion_on_every_benchmark(name, horizon):
    m = model(name)
    discount = 0.9
    rng = np.random.default_rng(3)
    n = 6 if m.n_states * m.n_joint_observations ** (horizon - 1) > 1000 else 12
    tables = with_shared_prefixes(random_tables(m, horizon, n, rng), rng)
    slow = [
        joint_policy_value_reference(m, [t[p] for t in tables], horizon, discount)
        for p in range(n)
    ]
    ev = Evaluator(m, horizon, discount, chunk_cells=200)  # old path: several chunks
    joint = ev.joint_tables(tables)
    fast = {
        "exact": ev.exact(tables),
        "grouped walk": exact_values(ev.arrays, joint, grouped=True),
        "dense walk": exact_values(ev.arrays, joint, grouped=False),
        "vectorized": ev.exact_vectorized(tables),
        "depth-first": depth_first_values(ev.arrays, joint),
    }
    for label, values in fast.items():
        np.testing.assert_allclose(values[:n], slow, rtol=0, atol=1e-9, err_msg=label)
        copies = n // 3
        np.testing.assert_allclose(
            values[n : n + copies], values[:copies], rtol=0, atol=1e-12
        )


def test_batches_split_across_kernel_calls_give_the_same_values(monkeypatch):
    m = model("boxPushingUAI07")
    tables = random_tables(m, 3, 50, np.random.default_rng(4))
    whole = Evaluator(m, 3).exact(tables)
    monkeypatch.setattr(evaluation, "POOL_LIMIT", 1)  # one particle per call
    split = Evaluator(m, 3)
    assert split._particles_per_call == 1
    np.testing.assert_allclose(split.exact(tables), whole, rtol=0, atol=1e-12)


def test_a_batch_of_one_and_of_none():
    m = model("dectiger")
    ev = Evaluator(m, 4)
    tables = random_tables(m, 4, 1, np.random.default_rng(5))
    expected = joint_policy_value_reference(m, [t[0] for t in tables], 4)
    assert ev.exact(tables)[0] == pytest.approx(expected, abs=1e-9)
    assert ev.exact([t[:0] for t in tables]).shape == (0,)


@pytest.mark.parametrize("path", ["exact", "simulate"])
def test_an_impossible_action_is_refused_naming_agent_and_history(path):
    m = model("dectiger")
    ev = Evaluator(m, 3)
    tables = random_tables(m, 3, 4, np.random.default_rng(6))
    tables[1][2, 5] = 3  # Dec-Tiger agents have actions 0..2
    call = {
        "exact": lambda: ev.exact(tables),
        "simulate": lambda: ev.simulate(
            tables, *ev.draw_episodes(5, np.random.default_rng(0))
        ),
    }[path]
    with pytest.raises(ValueError, match="agent 1, history 5: entry outside 0..2"):
        call()


def test_tables_of_the_wrong_width_are_refused():
    m = model("dectiger")
    tables = random_tables(m, 3, 4, np.random.default_rng(6))
    with pytest.raises(
        ValueError, match=r"horizon 4 has \[15, 15\] histories per agent"
    ):
        Evaluator(m, 4).exact(tables)


def test_sparse_transitions_give_the_same_values(monkeypatch):
    m = model("GridSmall")
    tables = random_tables(m, 3, 10, np.random.default_rng(0))
    dense = Evaluator(m, 3).exact_vectorized(tables)
    monkeypatch.setattr("pso_decpomdp.dpomdp.evaluation.evaluator.DENSE_STEP_LIMIT", 0)
    sparse = Evaluator(m, 3).exact_vectorized(tables)
    np.testing.assert_allclose(sparse, dense, atol=1e-12)


@pytest.mark.parametrize(
    "name, horizon",
    [
        ("dectiger", 4),
        ("GridSmall", 3),
        ("relay4", 3),
        ("Mars", 3),
        ("fireFighting_2_3_3", 3),
    ],
)
def test_montecarlo_equals_episode_loop_on_the_same_draws(name, horizon):
    m = model(name)
    evaluator = Evaluator(m, horizon, 0.9)
    tables = random_tables(m, horizon, 5, np.random.default_rng(1))
    draws = evaluator.draw_episodes(40, np.random.default_rng(2))
    slow = [
        simulate_reference(m, [t[p] for t in tables], horizon, 0.9, *draws)
        for p in range(5)
    ]
    np.testing.assert_allclose(evaluator.simulate(tables, *draws), slow, atol=1e-12)
    vectorized = evaluator.simulate_vectorized(tables, *draws)
    np.testing.assert_allclose(vectorized, slow, atol=1e-12)


@pytest.mark.parametrize(
    "name, horizon, optimum",
    [
        ("dectiger", 2, -4.0),  # docs/design.md §5
        ("GridSmall", 2, 0.91),  # masplan.org
        ("broadcastChannel", 2, 2.0),
        ("recycling", 2, 7.0),
        ("fireFighting_2_3_3", 2, -4.383496),
        ("dectiger", 3, 5.190812),  # docs/design.md §5: 3^7 x 3^7 = 4.8M joint policies
    ],
)
def test_exhaustive_optimum_equals_published_value(name, horizon, optimum):
    m = model(name)
    evaluator = Evaluator(m, horizon, 1.0)
    best = max(evaluator.exact(t).max() for t in all_joint_tables(m, horizon))
    assert best == pytest.approx(optimum, abs=1e-6)


def test_agents_tables_of_any_integer_type_give_the_same_values():
    m = model("dectiger")
    ev = Evaluator(m, 4)
    tables = random_tables(m, 4, 30, np.random.default_rng(8))
    expected = depth_first_values(ev.arrays, ev.joint_tables(tables))
    narrow = [t.astype(np.int32) for t in tables]
    np.testing.assert_allclose(ev.exact(narrow), expected, rtol=0, atol=1e-12)
    mixed = [tables[0], narrow[1]]
    np.testing.assert_allclose(ev.exact(mixed), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda t: [t[0].astype(float), t[1]], r"of \['float64', 'int64'\] per agent"),
        (lambda t: [t[0][0], t[1]], r"have \[\(15,\), \(4, 15\)\]"),
        (lambda t: [t[0], t[1][:3]], r"have \[\(4, 15\), \(3, 15\)\]"),
        (lambda t: t[:1], r"has \[15, 15\] histories per agent"),
    ],
)
def test_agents_tables_of_the_wrong_kind_are_refused(change, message):
    m = model("dectiger")
    tables = random_tables(m, 4, 4, np.random.default_rng(6))
    with pytest.raises(ValueError, match=message):
        Evaluator(m, 4).exact(change(tables))
