"""Compiled pieces of ``MLPPolicy.action_tables``: a swarm's networks on every history.

The swarm goes through in chunks of CHUNK particles with the particle axis last
(contiguous), so every inner loop runs over particles and vectorizes; the zero
inputs that history encodings are mostly made of are skipped. The two affine layers
run in numba, the activation in between stays numpy's (the function
``MLPPolicy.forward`` applies). Sums run in the order of ``forward``'s matrix
products (inputs, then bias), so the tables agree with ``np.argmax(forward(...))``
except where two outputs tie to the last bit (or weights are not finite). Loops
index arrays and never take row views, which would cost a reference count each.
"""

from __future__ import annotations

import numpy as np
from numba import njit

CHUNK = 256  # particles per pass: the activations stay in cache


@njit(cache=True)
def first_layer(weights, inputs, n_rows, n_inputs, hidden, block_size, shared):
    """Hidden pre-activations of a chunk: (A, B, hidden, n) float64.

    Args:
        weights: (n_params, n) float64, one particle per column (MLPPolicy's flat
            layout down each column).
        inputs: (A, B, n_inputs) float64, every agent's histories (zero-padded).
        n_rows: (A,) histories of each agent (rows past it are left 0).
        block_size: weights of one agent's network.
        shared: every agent reads block 0.
    """
    n_agents, n_b = inputs.shape[0], inputs.shape[1]
    n = weights.shape[1]
    out = np.zeros((n_agents, n_b, hidden, n))
    b1_at = n_inputs * hidden
    for i in range(n_agents):
        lo = 0 if shared else i * block_size
        for b in range(n_rows[i]):
            for k in range(n_inputs):
                x = inputs[i, b, k]
                if x == 0.0:
                    continue
                for j in range(hidden):
                    w = lo + k * hidden + j
                    for q in range(n):
                        out[i, b, j, q] += x * weights[w, q]
            for j in range(hidden):
                w = lo + b1_at + j
                for q in range(n):
                    out[i, b, j, q] += weights[w, q]
    return out


@njit(cache=True)
def argmax_layer(
    weights, activations, n_rows, n_inputs, n_outputs, n_actions, block_size, shared
):
    """Argmax over each agent's first n_actions[i] outputs: (A, B, n) int64."""
    n_agents, n_b, hidden, n = activations.shape
    w2_at = n_inputs * hidden + hidden
    b2_at = w2_at + hidden * n_outputs
    out = np.zeros((n_agents, n_b, n), dtype=np.int64)
    value = np.empty(n)
    best = np.empty(n)
    for i in range(n_agents):
        lo = 0 if shared else i * block_size
        for b in range(n_rows[i]):
            for o in range(n_actions[i]):
                for q in range(n):
                    value[q] = 0.0
                for j in range(hidden):
                    w = lo + w2_at + j * n_outputs + o
                    for q in range(n):
                        value[q] += activations[i, b, j, q] * weights[w, q]
                bias = lo + b2_at + o
                for q in range(n):
                    v = value[q] + weights[bias, q]
                    # np.argmax: the first maximum, and a NaN beats everything
                    if o == 0 or (
                        not np.isnan(best[q]) and (v > best[q] or np.isnan(v))
                    ):
                        best[q] = v
                        out[i, b, q] = o
    return out
