"""Discounts given as numbers and the infinite horizon (docs/long-horizons.md)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli, run_dirs

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation import fsc
from pso_decpomdp.dpomdp.evaluation.fsc import INFINITE_RTOL, FSCEvaluator
from pso_decpomdp.dpomdp.evaluation.fsc_chain import DENSE_ROWS, ProductChain
from pso_decpomdp.dpomdp.evaluation.fsc_reference import infinite_value_reference
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.policies.fsc import Controllers, FSCPolicy
from pso_decpomdp.problems.dpomdp import DPOMDP, parse_discount, parse_horizon
from pso_decpomdp.rundir.limits import SizeError


@pytest.mark.parametrize(
    "given, gamma", [("one", 1.0), (0.9, 0.9), (1, 1.0), ("0.5", 0.5)]
)
def test_a_discount_is_one_file_or_a_number_in_0_1(given, gamma):
    assert parse_discount(given, file_discount=0.25) == gamma
    assert parse_discount("file", file_discount=0.25) == 0.25


@pytest.mark.parametrize("bad", [0, 1.5, math.nan, "banana", -0.1, True])
def test_a_bad_discount_is_refused(bad):
    with pytest.raises(ValueError, match="discount must be 'one', 'file' or a number"):
        parse_discount(bad, file_discount=0.9)


def test_the_gamma_09_rows_give_the_known_optimum():
    problem = DPOMDP(instance="dectiger", horizon=4, discount=0.9)
    assert problem.gamma == 0.9
    assert problem.optimum.value == 2.455208
    assert DPOMDP(instance="dectiger", horizon=4).optimum.value == 4.802755
    # recycling's file says 0.9: discount=file and discount=0.9 are the same rows
    assert DPOMDP(instance="recycling", horizon=10, discount="file").known_optimum == (
        DPOMDP(instance="recycling", horizon=10, discount=0.9).known_optimum
    )
    assert DPOMDP(instance="dectiger", horizon=4, discount=0.8).optimum is None


def test_an_infinite_horizon_is_parsed_and_needs_gamma_below_1():
    assert parse_horizon("inf") == math.inf and parse_horizon(math.inf) == math.inf
    assert parse_horizon(7) == 7
    for bad in (0, 2.5, "banana", -math.inf, True):
        with pytest.raises(ValueError, match="horizon must be an integer"):
            parse_horizon(bad)
    with pytest.raises(ValueError, match="horizon=inf needs a discount below 1"):
        DPOMDP(instance="dectiger", horizon="inf")
    problem = DPOMDP(instance="dectiger", horizon="inf", discount=0.9)
    assert problem.optimum is None and benchmarks.optimum("dectiger", math.inf) is None
    with pytest.raises(ValueError, match="infinitely many observation histories"):
        problem.check_form("action_tables")
    with pytest.raises(ValueError, match="montecarlo cannot sample endless"):
        DPOMDP(
            instance="dectiger", horizon="inf", discount=0.9, evaluation="montecarlo"
        )


@pytest.mark.parametrize("override", ["problem.discount=banana", "problem.horizon=inf"])
def test_bad_long_horizon_overrides_exit_2_in_one_line(tmp_path, override):
    done = run_cli(
        "problem=dpomdp",
        "problem.instance=dectiger",
        "policy=fsc",
        override,
        "trials=1",
        "iterations=1",
        "n_particles=2",
        cwd=tmp_path,
        timeout=120,
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("decpomdp-pso: error: problem")
    assert run_dirs(tmp_path) == []


# -- the infinite horizon: the product chain's linear solve ---------------------------
def _batch(name: str, nodes: int, n: int, seed: int = 0, scale: float = 2.0):
    m = load_dpomdp(benchmarks.instance_path(name))
    policy = FSCPolicy(m.n_actions, m.n_observations, nodes=nodes)
    params = np.random.default_rng(seed).normal(scale=scale, size=(n, policy.n_params))
    return m, policy.controllers(params)


@pytest.mark.parametrize(
    "name, nodes", [("dectiger", 2), ("broadcastChannel", 3), ("recycling", 2)]
)
def test_infinite_value_equals_the_plain_loop_reference(name, nodes):
    m, c = _batch(name, nodes, 3)
    fast = FSCEvaluator(m, math.inf, 0.9).exact(c)
    dense = ProductChain(m).infinite_dense(c, 0.9)
    for p in range(3):
        ref = infinite_value_reference(
            m, [a[p] for a in c.actions], [t[p] for t in c.transitions], 0.9
        )
        assert fast[p] == pytest.approx(ref, rel=1e-10, abs=1e-10)
        assert dense[p] == pytest.approx(ref, rel=1e-10, abs=1e-10)


@pytest.mark.parametrize("name", ["dectiger", "GridSmall", "boxPushingUAI07"])
def test_infinite_value_is_the_long_horizon_limit_within_the_tail_bound(name):
    m, c = _batch(name, 2, 5)
    gamma, h = 0.9, 250
    limit = FSCEvaluator(m, math.inf, gamma).exact(c)
    truncated = FSCEvaluator(m, h, gamma).exact(c)
    tail = gamma**h * np.abs(m.R).max() / (1 - gamma)
    assert np.all(np.abs(limit - truncated) <= tail + 1e-9)
    # and the truncation is visible at a short horizon (the test can fail)
    short = FSCEvaluator(m, 5, gamma).exact(c)
    assert np.abs(limit - short).max() > 1e-3


def test_sparse_and_dense_solves_agree_on_a_large_model():
    m, c = _batch("boxPushingUAI07", 2, 3)  # n = 400 rows: the sparse branch
    chain = ProductChain(m)
    assert m.n_states * 4 > DENSE_ROWS
    assert np.allclose(chain.infinite(c, 0.9), chain.infinite_dense(c, 0.9), atol=1e-9)
    finite = chain.finite_dense(c, 20, 0.9)
    assert np.allclose(finite, FSCEvaluator(m, 20, 0.9).exact(c), atol=1e-9)


@pytest.mark.parametrize(
    "name, nodes, gamma, scale",
    [
        ("boxPushingUAI07", 2, 0.9, 2.0),  # 400 rows: the chain's sparse branch
        ("boxPushingUAI07", 2, 0.99, 30.0),  # near-deterministic, slow mixing
        ("fireFighting_2_3_3", 2, 0.9, 2.0),  # dense observations
        ("dectiger", 3, 0.5, 30.0),
        ("GridSmall", 2, 0.95, 1.0),
    ],
)
def test_bicgstab_values_equal_the_chain_within_their_certified_bound(
    name, nodes, gamma, scale
):
    m, c = _batch(name, nodes, 70, scale=scale)  # more than one block of lanes
    evaluator = FSCEvaluator(m, math.inf, gamma)
    values, certified = evaluator._krylov(c)
    assert certified.all()  # no controller needed the chain here
    reference = ProductChain(m).infinite(c, gamma)
    bound = INFINITE_RTOL * np.abs(m.R).max() / (1 - gamma)
    assert np.abs(values - reference).max() <= bound
    assert np.array_equal(evaluator.exact(c), values)


def test_a_controller_bicgstab_cannot_certify_is_solved_by_the_chain(monkeypatch):
    m, c = _batch("dectiger", 2, 5)
    evaluator = FSCEvaluator(m, math.inf, 0.9)
    monkeypatch.setattr(fsc, "INFINITE_RTOL", 0.0)  # nothing can be certified
    values, certified = evaluator._krylov(c)
    assert not certified.any()
    reference = ProductChain(m).infinite(c, 0.9)
    assert np.allclose(values, reference, rtol=1e-8)  # the iterate, uncertified
    assert np.array_equal(evaluator.exact(c), reference)


def test_the_6_node_dec_tiger_controller_is_worth_13_4486_at_gamma_09():
    """The h = 3 optimum (listen, listen, open when both heard the same side twice)
    repeated: nodes 0 -> 1/2 (first observation) -> 3/4/5 -> open or listen on."""
    m = load_dpomdp(benchmarks.instance_path("dectiger"))
    controllers = periodic_dec_tiger()
    assert FSCEvaluator(m, math.inf, 0.9).exact(controllers)[0] == pytest.approx(
        13.4486, abs=1e-4
    )
    assert FSCEvaluator(m, 10, 1.0).exact(controllers)[0] == pytest.approx(
        13.5724, abs=1e-4
    )


def periodic_dec_tiger() -> Controllers:
    """One agent's 6-node controller, the same for both agents (hear-left = 0)."""
    listen, open_left, open_right = 0, 1, 2
    act = [listen, listen, listen, open_right, open_left, listen]
    # node 0 start; 1 heard left once, 2 heard right once; 3 left twice, 4 right twice,
    # 5 mixed (listen once more to stay in step); 3/4/5 return to the start
    moves = [[1, 2], [3, 5], [5, 4], [0, 0], [0, 0], [0, 0]]
    pi = np.eye(3)[act][None]
    eta = np.eye(6)[np.array(moves)][None]
    return Controllers([pi, pi], [eta, eta])


def test_an_oversized_chain_is_refused_before_allocation(monkeypatch):
    monkeypatch.setenv("DECPOMDP_PSO_MAX_MEMORY", "1MB")
    m, c = _batch("boxPushingUAI07", 2, 2)
    with pytest.raises(SizeError, match="dense product chains"):
        ProductChain(m).infinite_dense(c, 0.9)
    with pytest.raises(SizeError, match="sparse product chain"):
        ProductChain(m).infinite(c, 0.9)


@pytest.mark.parametrize(
    "name, nodes, horizon",
    [
        ("boxPushingUAI07", 2, 20),
        ("Mars", 2, 6),
        ("GridSmall", 3, 15),
        ("recycling", 3, 30),
        ("fireFighting_2_3_3", 2, 10),
        ("dectiger", 3, 12),
    ],
)
def test_the_sparse_kernel_equals_the_dense_kernel(name, nodes, horizon):
    m, c = _batch(name, nodes, 70)  # more than one block of lanes
    evaluator = FSCEvaluator(m, horizon, 0.9)
    sparse = name not in ("fireFighting_2_3_3", "dectiger")
    assert evaluator.sparse_observations == sparse
    evaluator.__dict__["sparse_observations"] = True  # the sparse kernel on any model
    assert np.allclose(
        evaluator.exact(c), evaluator.exact_dense(c), rtol=1e-12, atol=1e-9
    )


def test_the_heat_map_colours_a_large_gap_dark_whatever_the_score():
    import pandas as pd

    from pso_decpomdp.report.leaderboard.figures import gap_shade, gap_text
    from pso_decpomdp.report.leaderboard.tables import reference_gaps

    summary = pd.DataFrame(
        {
            "cell": ["dectiger-h10", "dectiger-h10", "dectiger-inf", "dectiger-inf"],
            "budget": [100] * 4,
            "searcher": ["pso-fsc", "random-fsc"] * 2,
            "mean": [-10.5, -250.0, 13.0, -20.0],
            "best": [-9.0, -200.0, 13.4486, -20.0],
            "optimum": [15.184, 15.184, np.nan, np.nan],
        }
    )
    gaps = reference_gaps(summary).set_index(["cell", "searcher"])
    # the case: a normalized score of 0.91, but 169% below the optimum
    assert gaps.loc[("dectiger-h10", "pso-fsc"), "rel_gap_to_reference"] == (
        pytest.approx((15.184 + 10.5) / 15.184)
    )
    assert gap_shade(np.array([1.69]))[0] == 0.0 and gap_text(1.69) == "gap 169%"
    assert gap_shade(np.array([0.0]))[0] == 1.0 and gap_text(0.0) == "gap 0"
    # no published optimum: the best value reached on the cell is the reference
    inf = gaps.loc[("dectiger-inf", "pso-fsc")]
    assert inf["reference_kind"] == "best known" and inf["reference"] == 13.4486


def test_the_commands_of_the_long_horizons_page_compose_and_build():
    from hydra import compose, initialize_config_module

    from pso_decpomdp.experiment import cli

    page = (
        Path(__file__).resolve().parents[1] / "docs" / "long-horizons.md"
    ).read_text()
    commands = [
        line.split()[1:]
        for line in page.splitlines()
        if line.startswith("decpomdp-pso ")
    ]
    assert len(commands) == 3
    for overrides in commands:
        with initialize_config_module("pso_decpomdp.conf", version_base="1.3"):
            cfg = compose("config", overrides=overrides, return_hydra_config=False)
        problem, policy, _ = cli.build(cfg)
        assert problem.gamma < 1 or problem.horizon < math.inf
        assert policy.nodes >= 1


def test_the_memory_estimate_holds_the_krylov_vectors_not_the_chain():
    problem = DPOMDP(instance="Mars", horizon="inf", discount=0.9)
    policy = FSCPolicy.for_problem(problem, nodes=3)
    finite = DPOMDP(instance="Mars", horizon=100, discount=0.9)
    krylov = problem.controller_evaluator.krylov_bytes(3)
    assert krylov == 8.0 * 12 * 256 * 9 * 64  # 12 vectors of 256 x 3^2 rows x BLOCK
    assert problem.memory_estimate(40, policy) == pytest.approx(
        krylov + finite.memory_estimate(40, policy)
    )


def test_mars_with_16_nodes_and_64_particles_is_estimated_within_a_gigabyte():
    # Issue 27: the chain's 19.5 GB refused it; the run peaked at 648 MB (RSS).
    problem = DPOMDP(instance="Mars", horizon="inf", discount=0.9)
    policy = FSCPolicy.for_problem(problem, nodes=16)
    estimate = problem.memory_estimate(64, policy)
    assert 4e8 < estimate < 1e9
    assert problem.controller_evaluator.chain.controller_bytes(16) > 1e10


def test_the_fitness_bound_of_an_infinite_horizon_is_the_upper_bound():
    """Exact evaluation: the model's upper bound (well below the geometric sum
    sum_t gamma^t max R = 200); Monte-Carlo: the geometric sum."""
    problem = DPOMDP(instance="dectiger", horizon="inf", discount=0.9)
    assert problem.fitness_bound == problem.upper_bound
    assert 13.4486 <= problem.fitness_bound < 10 * problem.model.R.max()
    sampled = DPOMDP(instance="dectiger", horizon=30, discount=0.9,
                     evaluation="montecarlo")
    assert sampled.fitness_bound == pytest.approx(
        sum(0.9**t for t in range(30)) * sampled.model.R.max())
