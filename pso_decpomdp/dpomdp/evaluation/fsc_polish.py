"""Deterministic polish of a joint finite-state controller: a best-improvement climb.

A deterministic joint controller is a vector of integer entries: per agent, the
action of each node (K entries in 0..A_i-1), then the next node of each (node,
observation) (K * O_i entries in 0..K-1). Each sweep evaluates, in one batched exact
evaluation, every controller that differs in one entry or in two (two are needed to
change what both agents do at once: the broadcast channel's "agent 2 sends first"
is two entries in two agents), and moves to the best if it is strictly better; the
climb stops at a local optimum. The searchers over softmax logits end near
deterministic controllers, so polishing the argmax of their best one is cheap.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from pso_decpomdp.dpomdp.evaluation.fsc import FSCEvaluator
from pso_decpomdp.policies.fsc import Controllers, FSCPolicy

IMPROVEMENT = 1e-9  # a move must gain this much (float noise is not a gain)
CHUNK = 4096  # controllers per evaluation call


def entry_ranges(policy: FSCPolicy) -> np.ndarray:
    """(E,) how many values each entry of a deterministic joint controller takes."""
    parts = []
    for a, o in zip(policy.n_actions, policy.n_observations):
        parts += [np.full(policy.nodes, a), np.full(policy.nodes * o, policy.nodes)]
    return np.concatenate(parts)


def argmax_entries(policy: FSCPolicy, params: np.ndarray) -> np.ndarray:
    """(E,) the entries of the argmax controller of one particle's logits."""
    actions, moves = policy.logits(np.asarray(params, dtype=float)[None, :])
    parts = []
    for a, m in zip(actions, moves):
        parts += [a[0].argmax(axis=-1), m[0].argmax(axis=-1).ravel()]
    return np.concatenate(parts)


def entries_to_params(policy: FSCPolicy, entries: np.ndarray) -> np.ndarray:
    """Logits (n_params,) whose argmax is ``entries`` (read with deterministic=True)."""
    return np.concatenate([np.eye(r)[v] for v, r in zip(entries, entry_ranges(policy))])


def controllers(policy: FSCPolicy, batch: np.ndarray) -> Controllers:
    """One-hot probabilities of a batch (N, E) of deterministic joint controllers."""
    k, n, start = policy.nodes, batch.shape[0], 0
    actions, moves = [], []
    for a, o in zip(policy.n_actions, policy.n_observations):
        actions.append(np.eye(a)[batch[:, start : start + k]])
        start += k
        moves.append(np.eye(k)[batch[:, start : start + k * o]].reshape(n, k, o, k))
        start += k * o
    return Controllers(actions, moves)


def neighbours(entries: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """(M, E) every controller that differs from ``entries`` in one or two entries."""
    singles = [
        (e, v) for e in range(entries.size) for v in range(ranges[e]) if v != entries[e]
    ]
    rows = []
    for e, v in singles:
        row = entries.copy()
        row[e] = v
        rows.append(row)
    for (e1, v1), (e2, v2) in combinations(singles, 2):
        if e1 != e2:
            row = entries.copy()
            row[e1], row[e2] = v1, v2
            rows.append(row)
    return np.array(rows, dtype=np.int64).reshape(-1, entries.size)


def values(evaluator: FSCEvaluator, policy: FSCPolicy, batch: np.ndarray) -> np.ndarray:
    """Exact values (N,) of a batch of deterministic joint controllers, in chunks."""
    return np.concatenate(
        [
            evaluator.exact(controllers(policy, batch[i : i + CHUNK]))
            for i in range(0, len(batch), CHUNK)
        ]
    )


def polish(
    evaluator: FSCEvaluator,
    policy: FSCPolicy,
    entries: np.ndarray,
    max_sweeps: int = 100,
) -> tuple[np.ndarray, float, int]:
    """Climb from ``entries``; returns (entries, their exact value, sweeps made)."""
    ranges = entry_ranges(policy)
    current = np.asarray(entries, dtype=np.int64)
    value = float(values(evaluator, policy, current[None])[0])
    for sweep in range(max_sweeps):
        candidates = neighbours(current, ranges)
        if candidates.size == 0:
            return current, value, sweep
        found = values(evaluator, policy, candidates)
        best = int(np.argmax(found))
        if found[best] <= value + IMPROVEMENT:
            return current, value, sweep
        current, value = candidates[best], float(found[best])
    return current, value, max_sweeps
