"""Joint node-pair best responses (planners/pair_sweeps.py) against brute force."""

from __future__ import annotations

from functools import cache
from itertools import product

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator
from pso_decpomdp.dpomdp.parser import load_dpomdp
from pso_decpomdp.planners.assignment_kernel import assignment_compiled
from pso_decpomdp.planners.node_sweeps import choice_tables, forward, layer_values
from pso_decpomdp.planners.pair_sweeps import improve_pair, pair_sweep


@cache
def model(name):
    return load_dpomdp(benchmarks.instance_path(name))


def exact(w):
    return assignment_compiled(w, 10**6)


def random_controller(m, layers, width, seed):
    rng = np.random.default_rng(seed)
    actions = [rng.integers(0, a, (layers, width)) for a in m.n_actions]
    moves = [rng.integers(0, width, (layers, width, o)) for o in m.n_observations]
    return actions, moves


def value(ev, actions, moves):
    return layer_values(ev, actions, moves)[0][0] @ ev.model.start


def brute_force_pair(ev, actions, moves, t, x, y):
    """The best controller value over every choice of nodes x and y of layer t."""
    m = ev.model
    width = actions[0].shape[1]
    choices = [list(product(range(m.n_actions[i]),
                            product(range(width), repeat=m.n_observations[i])))
               for i in (0, 1)]
    best = -np.inf
    for (a1, d1), (a2, d2) in product(*choices):
        acts, mvs = [a.copy() for a in actions], [mv.copy() for mv in moves]
        acts[0][t][x], acts[1][t][y] = a1, a2
        mvs[0][t][x], mvs[1][t][y] = d1, d2
        best = max(best, value(ev, acts, mvs))
    return best


@pytest.mark.parametrize("name, layers, width, seed", [
    ("dectiger", 3, 2, 0), ("dectiger", 4, 2, 1), ("broadcastChannel", 3, 2, 2),
    ("recycling", 3, 2, 3),
])
def test_a_pair_step_reaches_the_brute_force_best_of_its_two_nodes(
        name, layers, width, seed):
    m = model(name)
    ev = LayeredEvaluator(m, layers, 1.0)
    actions, moves = random_controller(m, layers, width, seed)
    rho = np.zeros((m.n_states, width**2))
    rho[:, 0] = m.start
    values = layer_values(ev, actions, moves)
    checked = 0
    for t in range(layers):
        v_next = values[t + 1] if t + 1 < layers else np.zeros_like(values[0])
        for q in np.flatnonzero(rho.sum(axis=0) > 0):
            x, y = divmod(int(q), width)
            best = brute_force_pair(ev, actions, moves, t, x, y)
            acts, mvs = [a.copy() for a in actions], [mv.copy() for mv in moves]
            tables = [choice_tables(ev, acts, mvs, t, i, rho, v_next) for i in (0, 1)]
            improve_pair(ev, acts, mvs, t, x, y, rho, v_next, tables, exact)
            assert value(ev, acts, mvs) == pytest.approx(best, rel=1e-12, abs=1e-9)
            checked += 1
        rho = forward(ev, actions, moves, t, rho)
    assert checked >= layers


def test_a_pair_sweep_never_lowers_the_value_and_ends_at_a_fixed_point():
    m = model("dectiger")
    ev = LayeredEvaluator(m, 5, 1.0)
    for seed in range(3):
        actions, moves = random_controller(m, 5, 3, seed)
        before = value(ev, actions, moves)
        for _ in range(20):
            if not pair_sweep(ev, actions, moves, exact):
                break
            after = value(ev, actions, moves)
            assert after >= before - 1e-9
            before = after
        assert pair_sweep(ev, actions, moves, exact) == 0


@pytest.mark.parametrize("name, seed, single_value", [("dectiger", 1, -19.0),
                                                       ("boxPushingUAI07", 1, 18.1)])
def test_pairs_pass_the_single_node_fixed_point_on_coordination_cells(
        name, seed, single_value):
    """From a random controller (h = 3 or 4, width 2) the single-node sweeps stop
    where only both agents changing together helps (Dec-Tiger: both listen; box
    pushing: both push the large box); the pair sweeps pass it, below the optimum."""
    from pso_decpomdp.planners.node_sweeps import sweep

    m = model(name)
    h = 3 if name == "dectiger" else 4
    ev = LayeredEvaluator(m, h, 1.0)
    actions, moves = random_controller(m, h, 2, seed)
    single = ([a.copy() for a in actions], [mv.copy() for mv in moves])
    while sweep(ev, *single):
        pass
    assert value(ev, *single) == pytest.approx(single_value, abs=1e-9)
    while pair_sweep(ev, *single, exact):
        pass
    optimum = benchmarks.optimum(name, h, 1.0).value
    assert single_value + 1 < value(ev, *single) <= optimum + 1e-9
