"""Upper bounds (dpomdp/bounds.py): against the loop reference, hand-computed values,
every published optimum, and equal to the optimum where sharing observations gains
nothing."""

from __future__ import annotations

import math
from functools import cache
from itertools import product

import numpy as np
import pytest

from pso_decpomdp import benchmarks
from pso_decpomdp.dpomdp import bounds
from pso_decpomdp.dpomdp import bounds_reference as ref
from pso_decpomdp.dpomdp.parser import load_dpomdp

SMALL = ("dectiger", "broadcastChannel", "recycling", "2generals")


@cache
def _parsed(name):
    return load_dpomdp(benchmarks.instance_path(name))


def _model(name):
    """A fresh copy (the bound's cache must key on content, not identity)."""
    model = _parsed(name)
    return type(model)(**{f: getattr(model, f) for f in model.__dataclass_fields__})


@pytest.mark.parametrize("name", (*SMALL, "GridSmall"))
@pytest.mark.parametrize("discount", (1.0, 0.9))
def test_mdp_and_fib_backups_agree_with_the_loops(name, discount):
    model = _model(name)
    arrays = bounds.BoundArrays.of(model)
    for steps in (1, 2) if name == "GridSmall" else (1, 2, 3):
        np.testing.assert_allclose(
            bounds.iterate(arrays.mdp_backup, arrays, discount, steps),
            ref.mdp_q_reference(model, steps, discount), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(
            bounds.iterate(arrays.fib_backup, arrays, discount, steps),
            ref.fib_q_reference(model, steps, discount), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", SMALL)
@pytest.mark.parametrize("discount", (1.0, 0.9))
def test_the_belief_tree_agrees_with_the_recursion_at_every_depth(name, discount):
    model, horizon = _model(name), 3
    arrays = bounds.BoundArrays.of(model)
    levels = bounds.tree_levels(arrays, model.start, horizon, bounds.MAX_TREE_CELLS)
    assert len(levels) == horizon + 1
    for depth in range(horizon + 1):
        leaf = bounds.iterate(arrays.fib_backup, arrays, discount, horizon - depth)
        fast = bounds.tree_value(arrays, levels[: depth + 1], leaf, discount)
        slow = ref.upper_bound_reference(model, horizon, discount, depth)
        assert fast == pytest.approx(slow, rel=1e-11, abs=1e-11)


def test_dectiger_h2_by_hand():
    """QMDP and FIB: listen (-2), then open the tiger-free door (+20) = 18. The
    centralized tree: after two agreeing observations (probability 0.3725 each) open
    that door, worth 0.5 (0.7225 * 20 - 0.0225 * 50) = 6.6625; after disagreeing ones
    (0.1275 each) the belief is uniform and listening (-2) is best: -2 + 2 * 6.6625 -
    2 * 0.1275 * 2 = 10.815. The optimum, without sharing, is -4."""
    bound = bounds.upper_bound(_model("dectiger"), 2, 1.0)
    assert bound.mdp == pytest.approx(18.0)
    assert bound.fib == pytest.approx(18.0)
    assert bound.value == pytest.approx(10.815, abs=1e-12)
    assert bound.depth == 2


def test_dectiger_inf_mdp_bound_by_hand():
    """Seeing the state, open the free door every step: 20 / (1 - 0.9) = 200; from
    the uniform start, listen first: -2 + 0.9 * 200 = 178."""
    bound = bounds.upper_bound(_model("dectiger"), math.inf, 0.9)
    assert bound.mdp == pytest.approx(178.0, abs=1e-9)
    assert bound.mdp >= bound.fib >= bound.value >= 13.4486  # a periodic controller


# fireFighting_2_4_3 (2,025 states) only costs its parse here
@pytest.mark.parametrize("name", sorted(set(benchmarks.instances())
                                        - {"fireFighting_2_4_3"}))
def test_h1_bound_is_the_best_joint_action(name):
    """One step: no observation yet, so sharing changes nothing: the bound is the
    Dec-POMDP optimum max_a b0 . R(., a), by enumerating the joint actions."""
    model = _model(name)
    best = max(model.start @ model.R[:, model.joint_action(a)]
               for a in product(*map(range, model.n_actions)))
    assert bounds.upper_bound(model, 1, 1.0).value == pytest.approx(best, abs=1e-12)


# Long horizons of the slow test (fire fighting repeats one value to h = 1000).
LONG = (15, 20, 30, 50, 70, 100, 250, 500, 900, 1000)


def _published(slow: bool):
    rows = sorted(benchmarks.optima().items())
    if not slow:
        return [(k, v) for k, v in rows if k[1] <= 10]
    return [(k, v) for k, v in rows if k[1] > 10 and k[1] in LONG]


def _check_at_or_above(cells):
    for (name, horizon, discount), known in cells:
        bound = bounds.upper_bound(_model(name), horizon, discount)
        assert not benchmarks.exceeds_optimum(known.value, bound.value), (
            name, horizon, discount, known.value, bound)
        assert bound.mdp >= bound.fib - 1e-9 >= bound.value - 2e-9


def test_the_bound_is_at_or_above_every_published_optimum():
    _check_at_or_above(_published(slow=False))


@pytest.mark.slow
def test_the_bound_is_at_or_above_every_long_published_optimum():
    _check_at_or_above(_published(slow=True))


def test_the_bound_equals_the_optimum_where_sharing_gains_nothing():
    """The cells whose published optimum the bound meets: there the agents lose
    nothing by not communicating (at full tree depth the bound is the centralized
    optimum). The tests find them; these must be among them."""
    equal = {
        key for key, known in _published(slow=False)
        if abs(bounds.upper_bound(_model(key[0]), key[1], key[2]).value - known.value)
        <= benchmarks.OPTIMUM_RTOL * max(1.0, abs(known.value))
    }
    expected = {("broadcastChannel", h, 1.0) for h in range(2, 11)} | {
        ("Mars", 2, 1.0), ("boxPushingUAI07", 2, 1.0), ("Grid3x3corners", 2, 1.0),
        ("prisoners", 2, 1.0), ("oneDoor_2_7_0.20_0.00_0_2", 4, 1.0),
    }
    assert expected <= equal, expected - equal


@pytest.mark.parametrize("name", ("dectiger", "broadcastChannel", "recycling",
                                  "GridSmall", "boxPushingUAI07"))
def test_the_infinite_horizon_bound_is_certified(name):
    """No finite-horizon optimum at gamma = 0.9, continued by the worst reward
    forever, is above it; its FIB Q is a super-solution (H Q <= Q)."""
    model = _model(name)
    bound = bounds.upper_bound(model, math.inf, 0.9)
    tail = model.R.min() / (1 - 0.9)
    for (instance, horizon, discount), known in benchmarks.optima().items():
        if instance == name and discount == 0.9:
            assert known.value + 0.9**horizon * tail <= bound.value
    arrays = bounds.BoundArrays.of(model)
    q = bounds.certified_fixed_point(arrays.fib_backup, arrays, 0.9)
    assert (arrays.fib_backup(q, 0.9) <= q + 1e-12 * np.abs(q).max()).all()
    assert (model.start @ q).max() == pytest.approx(bound.fib)


def test_the_bound_is_cached_by_model_content():
    first, second = _model("GridSmall"), _model("GridSmall")
    assert first is not second
    assert bounds.model_hash(first) == bounds.model_hash(second)
    assert bounds.model_hash(first) != bounds.model_hash(_model("dectiger"))
    assert bounds.upper_bound(first, 4, 1.0) is bounds.upper_bound(second, 4, 1.0)
    assert bounds.upper_bound(first, 4, 0.9) is not bounds.upper_bound(first, 4, 1.0)


def test_a_small_tree_limit_gives_a_shallower_looser_bound():
    model = _model("dectiger")
    deep = bounds.upper_bound(model, 4, 1.0)
    shallow = bounds.upper_bound(model, 4, 1.0, max_tree_cells=100)
    assert (deep.depth, shallow.depth) == (4, 1)
    assert shallow.value > deep.value
    assert shallow.value == pytest.approx(
        ref.upper_bound_reference(model, 4, 1.0, depth=1), rel=1e-12)


def test_bad_horizons_are_refused():
    model = _model("dectiger")
    with pytest.raises(ValueError, match="discount below 1"):
        bounds.upper_bound(model, math.inf, 1.0)
    with pytest.raises(ValueError, match="integer >= 1"):
        bounds.upper_bound(model, 0, 1.0)
