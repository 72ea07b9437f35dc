"""Clocks: open-loop periodic controllers, found by coordinate ascent with the model.

A clock of period N is a controller whose node advances 0 -> 1 -> ... -> N-1 -> 0
whatever it observes; node j takes a fixed action. Every agent's clock ticks in step,
so a joint clock is a cyclic sequence of N joint actions, and its value needs only
the distribution over states: d_{t+1} = d_t T(a_{t mod N}), reward d_t . R(., a_t).
Memory used as a counter is what the broadcast channel rewards (the busy sender
pauses every N-th step so the other can send), and small controllers cannot express
it. ``best_clock`` climbs from the best constant joint action by best-improvement
changes of one node's joint action, evaluating all N |A| changes at once.

At an infinite horizon the search ranks clocks by the sum up to the step where
gamma^t < ``TAIL`` (an error of at most TAIL max|R| / (1 - gamma): 88 steps at
gamma = 0.9), and at most ``MAX_STEPS`` steps (near gamma = 1 the first 1,000 steps
rank cycles by their reward per step); the runner evaluates the result exactly.
"""

from __future__ import annotations

import math

import numpy as np

from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.rundir import limits

TAIL = 1e-4  # the search's infinite-horizon truncation, relative to max|R| / (1-gamma)
MAX_STEPS = 1000
IMPROVEMENT = 1e-9
CHUNK = 512  # clocks per batched evaluation


def search_horizon(model: TabularDecPOMDP, horizon: float, discount: float) -> int:
    """Steps the search simulates: h, or until gamma^t < TAIL, at most MAX_STEPS."""
    if math.isfinite(horizon):
        return int(horizon)
    steps = math.ceil(math.log(TAIL) / math.log(discount))
    return max(1, min(steps, MAX_STEPS))


def clock_values(
    model: TabularDecPOMDP, sequences: np.ndarray, steps: int, discount: float
) -> np.ndarray:
    """(B,) value of each cyclic joint-action sequence (B, N), ``steps`` steps."""
    b, n = sequences.shape
    s = model.n_states
    limits.check_size(f"the clock search's {b:,} state distributions", 8.0 * b * s * s)
    out = np.empty(b)
    for lo in range(0, b, CHUNK):
        seq = sequences[lo : lo + CHUNK]
        d = np.broadcast_to(model.start, (len(seq), s)).copy()
        total = np.zeros(len(seq))
        rows = np.arange(len(seq))
        for t in range(steps):
            a = seq[:, t % n]
            total += discount**t * np.einsum("bs,sb->b", d, model.R[:, a])
            if t < steps - 1:
                d = _step(model, d, a, rows)
        out[lo : lo + CHUNK] = total
    return out


def _step(model: TabularDecPOMDP, d: np.ndarray, a: np.ndarray, rows: np.ndarray):
    """d'(s') = sum_s d(s) T(s' | s, a) for each row's own joint action (CSR T)."""
    out = np.zeros_like(d)
    for action in np.unique(a):
        mine = rows[a == action]
        out[mine] = (model.T_blocks[action].T @ d[mine].T).T
    return out


def best_clock(
    model: TabularDecPOMDP,
    period: int,
    horizon: float,
    discount: float,
    max_sweeps: int = 200,
) -> tuple[np.ndarray, float]:
    """(joint actions (N,), value) by best-improvement ascent from the best constant."""
    steps = search_horizon(model, horizon, discount)
    ja = model.n_joint_actions
    constant = np.repeat(np.arange(ja)[:, None], period, axis=1)
    found = clock_values(model, constant, steps, discount)
    current, value = constant[int(np.argmax(found))], float(found.max())
    for _ in range(max_sweeps):
        candidates = np.repeat(current[None], period * ja, axis=0)
        candidates[np.arange(period * ja), np.repeat(np.arange(period), ja)] = np.tile(
            np.arange(ja), period
        )
        found = clock_values(model, candidates, steps, discount)
        best = int(np.argmax(found))
        if found[best] <= value + IMPROVEMENT:
            break
        current, value = candidates[best], float(found[best])
    return current, value
