"""A finite Dec-POMDP at horizon h as the flat arrays the compiled evaluators read.

Built once per evaluator, so a call does no model-dependent work. Agent tables are
read from one (P, C) matrix, the agents' tables side by side (agent i's history k is
column ``column_offset[i] + k``, histories.py order). A joint history is held as one
column per agent; ``child_column[c, o]`` is the column of history c extended by
observation o.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pso_decpomdp.dpomdp.histories import history_count, history_offsets
from pso_decpomdp.dpomdp.model import TabularDecPOMDP, strides


class ModelArrays(NamedTuple):
    """Arrays of one (model, horizon, discount); shapes use C = sum_i H_i."""

    root_columns: np.ndarray  # (n_agents,) column of each agent's empty history
    child_column: np.ndarray  # (C, max_i |Omega_i|) int64; -1 past the horizon
    column_actions: np.ndarray  # (C,) |A_i| of the column's agent (for checks)
    observation_of: np.ndarray  # (JO, n_agents) each agent's part of jo
    action_stride: np.ndarray  # (n_agents,) joint action = sum_i a_i * stride_i
    start: np.ndarray  # (S,)
    t_indptr: np.ndarray  # T as CSR: row ja * S + s lists s' and T(s'|s, ja)
    t_indices: np.ndarray
    t_data: np.ndarray
    t_cumulative: np.ndarray  # running sum of t_data within each row
    observation: np.ndarray  # (JA, JO, S') O(jo | ja, s'), s' contiguous
    observation_cumulative: np.ndarray  # (JA, S', JO) running sum over jo
    reward: np.ndarray  # (S, JA) expected R(s, ja)
    discounts: np.ndarray  # (h,) gamma^t


def model_arrays(
    model: TabularDecPOMDP, horizon: int, discount: float = 1.0
) -> ModelArrays:
    """Flatten ``model`` for the compiled evaluators at ``horizon`` steps."""
    counts = [history_count(k, horizon) for k in model.n_observations]
    column_offset = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    n_columns = int(column_offset[-1])
    child = np.full((n_columns, max(model.n_observations)), -1, dtype=np.int64)
    column_actions = np.empty(n_columns, dtype=np.int64)
    for i, k in enumerate(model.n_observations):
        offsets = history_offsets(k, horizon)
        lo = column_offset[i]
        column_actions[lo : lo + counts[i]] = model.n_actions[i]
        for t in range(horizon - 1):
            code = np.arange(k**t)[:, None]  # (k^t, 1) histories of length t
            child[lo + offsets[t] + code, np.arange(k)] = (
                lo + offsets[t + 1] + code * k + np.arange(k)
            )
    T = model.T.copy()
    T.eliminate_zeros()
    T.sort_indices()
    return ModelArrays(
        root_columns=column_offset[:-1].copy(),
        child_column=child,
        column_actions=column_actions,
        observation_of=np.ascontiguousarray(model.joint_observation_components),
        action_stride=np.array(strides(model.n_actions), dtype=np.int64),
        start=np.ascontiguousarray(model.start, dtype=np.float64),
        t_indptr=T.indptr.astype(np.int64),
        t_indices=T.indices.astype(np.int64),
        t_data=T.data.astype(np.float64),
        t_cumulative=row_cumulative(T.data, T.indptr),
        observation=np.ascontiguousarray(model.O.transpose(0, 2, 1)),
        observation_cumulative=np.cumsum(model.O, axis=-1),
        reward=np.ascontiguousarray(model.R, dtype=np.float64),
        discounts=discount ** np.arange(horizon, dtype=np.float64),
    )


def row_cumulative(data: np.ndarray, indptr: np.ndarray) -> np.ndarray:
    """Running sum of CSR ``data`` within each row, added left to right (the order
    the reference's inverse CDF uses, so both pick the same outcome)."""
    lengths = np.diff(indptr)
    padded = np.zeros((len(lengths), max(int(lengths.max(initial=0)), 1)))
    within = np.arange(len(data)) - np.repeat(indptr[:-1], lengths)
    rows = np.repeat(np.arange(len(lengths)), lengths)
    padded[rows, within] = data
    return np.cumsum(padded, axis=1)[rows, within]
