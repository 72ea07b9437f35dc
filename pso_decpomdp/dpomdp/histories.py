"""Observation histories of a finite-horizon Dec-POMDP: indexing and network inputs.

A deterministic policy of agent i maps each of its observation histories of length
0..h-1 to an action (there is no observation before the first action, as in MADP).
Histories of length t are numbered after all shorter ones, first observation most
significant: index = offset[t] + sum_k o_k * |Omega_i|^(t-1-k).
"""

from __future__ import annotations

from itertools import product

import numpy as np

Encoding = str  # "code" | "onehot"


def history_offsets(n_observations: int, horizon: int) -> np.ndarray:
    """(horizon + 1,) index of the first history of each length; last = count."""
    sizes = [n_observations**t for t in range(horizon)]
    return np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)


def history_count(n_observations: int, horizon: int) -> int:
    """Histories an agent can act on in ``horizon`` steps: sum_t |Omega_i|^t."""
    return int(history_offsets(n_observations, horizon)[-1])


def histories(n_observations: int, horizon: int) -> list[tuple[int, ...]]:
    """Every history of one agent, in index order."""
    out: list[tuple[int, ...]] = []
    for t in range(horizon):
        out.extend(product(range(n_observations), repeat=t))
    return out


def joint_history_indices(
    n_observations: tuple[int, ...], joint_components: np.ndarray, horizon: int
) -> list[np.ndarray]:
    """Per step t, (JO^t, n_agents) int: each agent's history index in joint history jh.

    A joint history of length t+1 is numbered ``jh * JO + jo`` from its prefix jh.
    """
    n_joint = joint_components.shape[0]
    offsets = [history_offsets(m, horizon + 1) for m in n_observations]
    current = np.zeros((1, len(n_observations)), dtype=np.int64)
    out = [current]
    for t in range(horizon - 1):
        codes = np.stack(
            [current[:, i] - offsets[i][t] for i in range(len(n_observations))], axis=1
        )
        sizes = np.array(n_observations)
        # (JH, 1, n) * |Omega| + (1, JO, n): append each joint observation.
        codes = codes[:, None, :] * sizes + joint_components[None, :, :]
        offset_next = np.array([o[t + 1] for o in offsets])
        current = (codes + offset_next).reshape(-1, len(n_observations))
        assert current.shape[0] == n_joint ** (t + 1)
        out.append(current)
    return out


def observation_codes(n_observations: int) -> np.ndarray:
    """Scalar input codes: -1/+1 for two observations (docs/design.md §2), evenly
    spaced else."""
    return np.linspace(-1.0, 1.0, n_observations)


def history_inputs(
    n_observations: tuple[int, ...], horizon: int, encoding: Encoding
) -> list[np.ndarray]:
    """Network inputs of every history, one (H_i, n_inputs) float array per agent.

    One slot per step of the horizon (docs/design.md §2): ``code`` puts the
    observation's code in
    its slot, ``onehot`` uses max_i |Omega_i| inputs per slot; unobserved slots are 0.
    The last slot is always 0 here, as no observation precedes the first action.
    """
    if encoding not in ("code", "onehot"):
        raise ValueError(f"encoding must be 'code' or 'onehot', got {encoding!r}")
    width = 1 if encoding == "code" else max(n_observations)
    out = []
    for m in n_observations:
        rows = histories(m, horizon)
        inputs = np.zeros((len(rows), horizon * width))
        codes = observation_codes(m)
        for r, history in enumerate(rows):
            for k, o in enumerate(history):
                if encoding == "code":
                    inputs[r, k] = codes[o]
                else:
                    inputs[r, k * width + o] = 1.0
        out.append(inputs)
    return out
