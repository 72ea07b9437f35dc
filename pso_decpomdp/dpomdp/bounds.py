"""Upper bounds on the value of a finite Dec-POMDP, from the model alone.

No decentralized policy beats the agents sharing every observation (the centralized
POMDP), and no POMDP policy beats seeing the state (the underlying MDP), so

    Dec-POMDP value <= centralized POMDP value <= FIB <= MDP bound (QMDP).

The fast informed bound (FIB; Hauskrecht, JAIR 13, 2000) backs up one Q(s, a) per
(state, joint action), maximizing over the next action per joint observation:

    Q(s, a) <- R(s, a) + gamma sum_o max_a' sum_s' T(s' | s, a) O(o | a, s') Q(s', a').

It is tightened by exact backups of the centralized belief tree from the start
distribution, as deep as ``max_tree_cells`` (summed over the levels) allows, its
leaves valued by the FIB of the remaining horizon; at full depth that is the
centralized POMDP's optimum. Beliefs stay unnormalized (every value here is
homogeneous of degree 1), and children with the same normalized belief are merged
(to ``MERGE_DECIMALS``; the bound is padded by what a merge can change, so it stays
>= the true value). At h = inf the FIB is iterated to a fixed point and certified:
with delta = max(H Q - Q, 0), Q + delta / (1 - gamma) is above the fixed point (H
is monotone and a gamma-contraction). docs/design.md §10.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from pso_decpomdp.rundir import limits

if TYPE_CHECKING:
    from pso_decpomdp.dpomdp.model import TabularDecPOMDP

# (belief node, joint action, joint observation, state) cells the belief tree may
# expand over all its levels: 2^22 floats = 32 MB at most in one level.
MAX_TREE_CELLS = 1 << 22
# Levels of the belief tree at most: at h = inf its leaves' looseness shrinks by
# gamma per level (0.9^100 < 3e-5), and a long finite tree of a tiny model ends too.
MAX_TREE_DEPTH = 100
# Normalized beliefs equal to this many decimals are one node of the belief tree.
MERGE_DECIMALS = 12
# h = inf: the fixed-point iteration stops at this residual (relative to max |R|)...
FIXED_POINT_TOL = 1e-11
# ... or after this many backups (gamma = 0.999 needs about 30,000).
MAX_BACKUPS = 100_000


@dataclass(frozen=True)
class UpperBound:
    """The bounds of one (model, horizon, discount), loosest first.

    Attributes:
        mdp: the MDP bound, max_a b0 . Q_MDP(., a).
        fib: the fast informed bound, max_a b0 . Q_FIB(., a).
        value: the tightest, the belief tree of depth ``depth`` over the FIB (equal
            to ``fib`` at depth 0).
        depth: exact belief-tree levels below the start (h at most).
    """

    mdp: float
    fib: float
    value: float
    depth: int


def model_hash(model: TabularDecPOMDP) -> str:
    """sha256 of the model's numbers (start, T, O, R): the cache key of its bounds."""
    digest = hashlib.sha256()
    T = model.T.tocsr()
    for array in (model.start, T.data, T.indices, T.indptr, model.O, model.R):
        contiguous = np.ascontiguousarray(array)
        digest.update(str((contiguous.dtype.str, contiguous.shape)).encode())
        digest.update(contiguous.tobytes())
    return digest.hexdigest()


_CACHE: dict[tuple[str, float, float, int], UpperBound] = {}


def upper_bound(
    model: TabularDecPOMDP,
    horizon: float,
    discount: float,
    max_tree_cells: int = MAX_TREE_CELLS,
) -> UpperBound:
    """The bounds at ``horizon`` (an integer >= 1, or math.inf with discount < 1),
    computed once per model content, horizon, discount and tree size (in-process
    cache).

    Returns:
        UpperBound: every value is >= the expected return of any joint policy
        (deterministic or stochastic, trees or controllers), higher is better.
    """
    infinite = math.isinf(horizon)
    if infinite and not discount < 1.0:
        raise ValueError("an infinite horizon needs a discount below 1")
    if not infinite and (int(horizon) != horizon or horizon < 1):
        raise ValueError(f"horizon must be an integer >= 1 or inf, got {horizon!r}")
    key = (model_hash(model), float(horizon), float(discount), int(max_tree_cells))
    if key not in _CACHE:
        _CACHE[key] = _compute(model, horizon, discount, max_tree_cells)
    return _CACHE[key]


def _compute(model, horizon, discount, max_tree_cells) -> UpperBound:
    arrays = BoundArrays.of(model)
    levels = tree_levels(arrays, model.start, horizon, max_tree_cells)
    depth = len(levels) - 1
    if math.isinf(horizon):
        q_mdp = certified_fixed_point(arrays.mdp_backup, arrays, discount)
        q_fib = certified_fixed_point(arrays.fib_backup, arrays, discount)
        q_leaf = q_fib
    else:
        q_mdp = iterate(arrays.mdp_backup, arrays, discount, int(horizon))
        q_fib, q_leaf = iterate_two(arrays.fib_backup, arrays, discount, int(horizon),
                                    int(horizon) - depth)
    start = model.start
    tree = tree_value(arrays, levels, q_leaf, discount)
    pad = merge_padding(arrays, levels, horizon, discount)
    return UpperBound(
        mdp=float((start @ q_mdp).max()),
        fib=float((start @ q_fib).max()),
        value=float(tree + pad),
        depth=depth,
    )


@dataclass(frozen=True)
class BoundArrays:
    """The model as the backups read it.

    ``G`` holds P(s', o | s, a) = T(s' | s, a) O(o | a, s') with one row per
    (a, o, s) that has any mass (``rows``: (a, o, s) of each row); ``Gt`` the same
    numbers with one row per start state s and columns (a, o, s'), for the tree.
    """

    n_states: int
    n_actions: int
    n_observations: int
    R: np.ndarray  # (S, JA)
    T: sp.csr_array  # (JA * S, S')
    G: sp.csr_array  # (rows, S')
    sum_over_o: sp.csr_array  # (JA * S, rows): adds each (a, s)'s rows
    Gt: sp.csr_array  # (S, JA * JO * S')

    @classmethod
    def of(cls, model: TabularDecPOMDP) -> BoundArrays:
        S, JA, JO = model.n_states, model.n_joint_actions, model.n_joint_observations
        # (transition entry, joint observation) products, three arrays of them
        limits.check_size("the upper bound's observation-transition table",
                          24.0 * model.T.nnz * JO)
        T = model.T.tocoo()
        a, s = np.divmod(T.row, S)  # row a * S + s
        s_next, p = T.col, T.data
        # (nnz(T), JO): the observation probabilities after each transition entry
        observed = model.O[a, s_next, :]
        entry, o = np.nonzero(observed)
        mass = p[entry] * observed[entry, o]
        a, s, s_next = a[entry], s[entry], s_next[entry]
        # one G row per distinct (a, o, s)
        flat = (a * JO + o) * S + s
        rows, row_of = np.unique(flat, return_inverse=True)
        G = sp.csr_array((mass, (row_of, s_next)), shape=(len(rows), S))
        row_a, rest = np.divmod(rows, JO * S)
        row_s = rest % S
        sum_over_o = sp.csr_array(
            (np.ones(len(rows)), (row_a * S + row_s, np.arange(len(rows)))),
            shape=(JA * S, len(rows)),
        )
        Gt = sp.csr_array(
            (mass, (s, (a * JO + o) * S + s_next)), shape=(S, JA * JO * S)
        )
        return cls(S, JA, JO, np.asarray(model.R, dtype=np.float64),
                   model.T.tocsr(), G, sum_over_o, Gt)

    def mdp_backup(self, Q: np.ndarray, discount: float) -> np.ndarray:
        """(S, JA) -> (S, JA): R + gamma T max_a' Q."""
        V = Q.max(axis=1)
        future = (self.T @ V).reshape(self.n_actions, self.n_states).T
        return self.R + discount * future

    def fib_backup(self, Q: np.ndarray, discount: float) -> np.ndarray:
        """(S, JA) -> (S, JA): the FIB backup of the module docstring."""
        best = (self.G @ Q).max(axis=1)  # (rows,): max_a' per (a, o, s)
        future = (self.sum_over_o @ best).reshape(self.n_actions, self.n_states).T
        return self.R + discount * future

    @property
    def reward_scale(self) -> float:
        return max(1.0, float(np.abs(self.R).max()))


def iterate(backup, arrays: BoundArrays, discount: float, steps: int) -> np.ndarray:
    """Q of ``steps`` remaining steps, from Q = 0."""
    Q = np.zeros((arrays.n_states, arrays.n_actions))
    for _ in range(steps):
        Q = backup(Q, discount)
    return Q


def iterate_two(backup, arrays, discount, steps: int, also: int):
    """(Q at ``steps``, Q at ``also`` <= steps) in one pass."""
    Q = np.zeros((arrays.n_states, arrays.n_actions))
    kept = Q
    for k in range(1, steps + 1):
        Q = backup(Q, discount)
        if k == also:
            kept = Q
    return Q, kept


def certified_fixed_point(backup, arrays: BoundArrays, discount: float) -> np.ndarray:
    """A Q >= the backup's fixed point: iterated from the upper start max R / (1 -
    gamma) to a small residual, then raised by delta / (1 - gamma), delta = max(HQ -
    Q, 0) (so Q + c satisfies H(Q + c) <= Q + c, and Q* = lim H^n (Q + c) <= Q + c)."""
    Q = np.full((arrays.n_states, arrays.n_actions), arrays.R.max() / (1 - discount))
    tol = FIXED_POINT_TOL * arrays.reward_scale
    for _ in range(MAX_BACKUPS):
        nxt = backup(Q, discount)
        change = float(np.abs(nxt - Q).max())
        Q = nxt
        if change <= tol:
            break
    delta = max(0.0, float((backup(Q, discount) - Q).max()))
    return Q + delta / (1.0 - discount)


def tree_levels(
    arrays: BoundArrays, start: np.ndarray, horizon: float, max_tree_cells: int
) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """The belief tree's levels, from the start down as deep as the size allows.

    Level t is (beliefs (N_t, S) normalized, parents (N_{t-1}, JA, JO) int: the node
    of level t each (parent, a, o) goes to, -1 where o has probability 0 and masses
    (N_{t-1}, JA, JO) of those transitions, the L1 distance merging moved a belief
    by at most); level 0 is the start alone. Not deeper than h or MAX_TREE_DEPTH.
    """
    S, JA, JO = arrays.n_states, arrays.n_actions, arrays.n_observations
    levels = [(start[None, :].astype(np.float64), None, None, 0.0)]
    cells = 0
    while len(levels) - 1 < min(horizon, MAX_TREE_DEPTH):
        beliefs = levels[-1][0]
        cells += len(beliefs) * JA * JO * S
        if cells > max_tree_cells:
            break
        children = np.asarray(arrays.Gt.T @ beliefs.T).T  # (N, JA * JO * S')
        children = children.reshape(len(beliefs), JA, JO, S)
        mass = children.sum(axis=3)  # (N, JA, JO): P(o, a | node) up to its mass
        live = mass > 0
        normalized = children[live] / mass[live][:, None]
        rounded = np.round(normalized, MERGE_DECIMALS)
        _, first, inverse = np.unique(
            rounded, axis=0, return_index=True, return_inverse=True
        )
        representatives = normalized[first]
        moved = np.abs(normalized - representatives[inverse.ravel()]).sum(axis=1)
        nodes = np.full(mass.shape, -1, dtype=np.int64)
        nodes[live] = inverse.ravel()
        levels.append((representatives, nodes, mass,
                       float(moved.max()) if moved.size else 0.0))
    return levels


def tree_value(arrays: BoundArrays, levels, q_leaf: np.ndarray, discount: float
               ) -> float:
    """The start's value: exact backups up the tree, leaves valued max_a b . Q_leaf."""
    value = (levels[-1][0] @ q_leaf).max(axis=1)  # (N_last,) per normalized belief
    for t in range(len(levels) - 1, 0, -1):
        nodes, mass = levels[t][1], levels[t][2]
        parents = levels[t - 1][0]
        child = np.where(nodes >= 0, value[np.maximum(nodes, 0)], 0.0) * mass
        value = (parents @ arrays.R + discount * child.sum(axis=2)).max(axis=1)
    return float(value[0])


def merge_padding(arrays: BoundArrays, levels, horizon: float, discount: float
                  ) -> float:
    """What merging can have changed: a belief moved by d (L1) changes a value whose
    alpha-vectors lie within max |R| times the remaining discounted steps by at most
    d times that, and each level's children carry total probability 1."""
    pad = 0.0
    for t in range(1, len(levels)):
        remaining = (1.0 / (1.0 - discount) if math.isinf(horizon)
                     else sum(discount**k for k in range(int(horizon) - t)))
        pad += discount**t * levels[t][3] * float(np.abs(arrays.R).max()) * remaining
    return pad
