"""The compiled exact assignment (planners/assignment_kernel.py) against its
vectorised reference (bounded_dp.assignment_exact) and brute force."""

from __future__ import annotations

from itertools import product

import numpy as np
import pytest

from pso_decpomdp.planners.assignment_kernel import assignment_compiled
from pso_decpomdp.planners.bounded_dp import assignment_exact


def brute_force(w):
    """Per action the best sum_o w(o1, o2, d1(o1), d2(o2)) over every d1, d2."""
    n_a, o1, o2, m1, m2 = w.shape
    best = np.full(n_a, -np.inf)
    for a in range(n_a):
        for d1 in product(range(m1), repeat=o1):
            for d2 in product(range(m2), repeat=o2):
                total = sum(w[a, x, y, d1[x], d2[y]]
                            for x in range(o1) for y in range(o2))
                best[a] = max(best[a], total)
    return best


def picked(w, deltas):
    rows = np.arange(w.shape[0])[:, None, None]
    x = np.arange(w.shape[1])[None, :, None]
    y = np.arange(w.shape[2])[None, None, :]
    return w[rows, x, y, deltas[0][:, :, None], deltas[1][:, None, :]].sum(axis=(1, 2))


@pytest.mark.parametrize("shape", [(3, 2, 2, 2, 2), (4, 3, 2, 3, 4), (5, 2, 3, 4, 3),
                                   (2, 3, 3, 1, 3), (3, 1, 2, 2, 2)])
def test_the_kernel_agrees_with_the_reference_and_brute_force(shape):
    w = np.random.default_rng(sum(shape)).normal(size=shape)
    value, deltas = assignment_compiled(w, 10_000)
    ref_value, ref_deltas = assignment_exact(w, 10_000)
    np.testing.assert_allclose(value, ref_value, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(value, brute_force(w), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(picked(w, deltas), value, rtol=1e-12, atol=1e-12)
    for got, ref in zip(deltas, ref_deltas):  # ties aside, the same choices
        np.testing.assert_array_equal(got, ref)


def test_ties_keep_the_first_choice_as_the_reference():
    w = np.zeros((2, 2, 3, 2, 2))
    w[1, 0, 0, 1, 1] = 1.0
    for (v, d), (rv, rd) in [(assignment_compiled(w, 100), assignment_exact(w, 100))]:
        np.testing.assert_array_equal(v, rv)
        for got, ref in zip(d, rd):
            np.testing.assert_array_equal(got, ref)


def test_the_kernel_refuses_beyond_the_limit_as_the_reference():
    w = np.zeros((2, 3, 3, 3, 3))
    assert assignment_compiled(w, 26) is None
    assert assignment_exact(w, 26) is None
    assert assignment_compiled(w, 27) is not None
