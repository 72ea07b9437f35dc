"""Bounded dynamic programming: policy trees built bottom-up, a few kept per step.

Memory-bounded DP (Seuken & Zilberstein 2007) with the point-based backup of PBPG
(Wu, Zilberstein & Chen 2010). From the last step up, layer t keeps at most
``max_trees`` policy trees per agent, the best joint trees at belief points that
heuristic rollouts from the start distribution reach at step t (IMBDP: a portfolio
of heuristics, ``heuristics``: the MDP policy on the sampled state, uniformly random
joint actions, and, from the second run on, the best controller found so far).

The backup at a belief b does not enumerate the |A_i| max_trees^|O_i| trees of each
agent. For a joint action a the choice of sub-tree per observation, delta_i: O_i ->
kept trees of layer t + 1, is an assignment over the value table

    w(o_1, o_2, q_1, q_2) = sum_s b(s) sum_s' T(s' | s, a) O(o_1 o_2 | a, s')
                            V_{t+1}(s', q_1, q_2),

maximizing sum_o w(o, delta_1(o_1), delta_2(o_2)): solved exactly by enumerating the
agent with fewer choices (max_trees^|O_i| <= ``exact_assignments``) and answering
each with the other's best choice per observation, else by alternating
maximization between the agents from ``alternation_starts`` starts. The best joint
action wins; its two trees join the layer unless already there. Each layer costs the
same, so the cost grows linearly in h.

The trees are a layered controller (policies/layered.py, selected and sized by this
planner's YAML): layer t holds the roots of the kept depth h - t trees, node 0 of
layer 0 the best joint tree at the start distribution. At h = inf (gamma < 1) the
layers are the truncation horizon H of ``tolerance`` (gamma^H max|R| / (1 - gamma)
<= tolerance) and the last layer returns to node 0 of layer 0: a periodic
controller, which the runner values exactly at h = inf.

Periodic candidates (``periods``): the DP over 1..periods steps only, its layers
repeated over the L layers (a leaf moves to the root), planned at the run's gamma
and, where gamma < 1, undiscounted (Dec-Tiger's listen-listen-open trees are best
at gamma = 1 but not at 0.9). Whichever closed controller is worth most (the
evaluator's exact value) is then improved by the node sweeps (node_sweeps.py).

Each ask is one run of the DP (``restarts`` runs per trial, fresh belief points from
``rng_ask`` each time) proposing one controller; the runner's evaluator scores it
and the best is kept. The planner's own value of a proposal (``planned_value``) is
the exact finite-horizon value of the same trees (the truncated one at h = inf).
Two agents (docs/long-horizons.md).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from itertools import product

import numpy as np

from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator
from pso_decpomdp.dpomdp.model import TabularDecPOMDP
from pso_decpomdp.optimizers.base import FLOAT, check_positive, keep_best
from pso_decpomdp.planners.assignment_kernel import assignment_compiled
from pso_decpomdp.planners.base import Planner
from pso_decpomdp.planners.layered_jesp import alternate
from pso_decpomdp.planners.node_sweeps import layer_values, sweep
from pso_decpomdp.planners.pair_sweeps import pair_sweep
from pso_decpomdp.planners.segments import best_split, concatenate
from pso_decpomdp.policies.base import WEIGHTS
from pso_decpomdp.policies.layered import LayeredPolicy, layers_for

HEURISTICS = ("mdp", "random", "policy")
ALTERNATIONS = 50  # rounds of alternating maximization at most (it stops when stable)
CHUNK = 1 << 22  # floats of one exact-assignment chunk
ROLLOUTS = 4  # sampled runs per belief point wanted, per heuristic
DISTINCT = 1e-3  # beliefs closer than this (L1) count as one point

log = logging.getLogger("pso_decpomdp")


@dataclass(frozen=True)
class BoundedDPState:
    """The best controller so far and the planner's value of its last proposal."""

    best_position: np.ndarray
    best_fitness: float
    iteration: int
    planned_value: float = math.nan


@dataclass(frozen=True)
class Layer:
    """One layer of kept trees: per agent actions (M,) and moves (M, O_i) into the
    next layer, and the joint nodes' values V (M^2, S)."""

    actions: list[np.ndarray]
    moves: list[np.ndarray]
    values: np.ndarray


def assignment_exact(w: np.ndarray, limit: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """The vectorised reference of the planner's compiled assignment
    (assignment_kernel.py; tests check the two agree). Best (value (A,),
    [delta_1 (A, O_1), delta_2 (A, O_2)]) of w (A, O1, O2, M1, M2)
    by enumerating the agent with fewer choices (at most ``limit``) and the other's
    best reply per observation; None where that agent has more than ``limit``."""
    n_a, o1, o2, m1, m2 = w.shape
    if m2**o2 <= m1**o1:
        enumerated, wt = 1, w.transpose(0, 1, 3, 2, 4)  # (A, O1, M1, O2, M2)
    else:
        enumerated, wt = 0, w.transpose(0, 2, 4, 1, 3)  # (A, O2, M2, O1, M1)
    n_obs, width = wt.shape[3], wt.shape[4]
    choices = np.array(list(product(range(width), repeat=n_obs)), dtype=np.int64)
    if len(choices) > limit:
        return None
    n_reply = wt.shape[1]
    per = max(1, CHUNK // (n_a * n_reply * wt.shape[2] * n_obs))
    rows = np.arange(n_a)
    best_value = np.full(n_a, -np.inf)
    best_choice = np.zeros((n_a, n_obs), dtype=np.int64)
    best_reply = np.zeros((n_a, n_reply), dtype=np.int64)
    columns = np.arange(n_obs)
    for lo in range(0, len(choices), per):
        d = choices[lo : lo + per]  # (D, n_obs)
        u = wt[:, :, :, columns, d].sum(axis=-1)  # (A, O_r, M_r, D)
        reply = u.argmax(axis=2)  # (A, O_r, D): the other's best choice
        total = u.max(axis=2).sum(axis=1)  # (A, D)
        k = total.argmax(axis=1)  # (A,)
        better = total[rows, k] > best_value
        best_value = np.where(better, total[rows, k], best_value)
        best_choice[better] = d[k[better]]
        best_reply[better] = reply[rows, :, k][better]
    deltas = [best_reply, best_choice] if enumerated == 1 else [best_choice, best_reply]
    return best_value, deltas


def assignment_alternating(
    w: np.ndarray, starts: int, rng: np.random.Generator
) -> tuple[np.ndarray, list[np.ndarray]]:
    """(value (A,), [delta_1, delta_2]) of w (A, O1, O2, M1, M2) by alternating
    maximization (each agent's best choice per observation given the other's) from
    ``starts`` starts: all-zeros, then random; the best local optimum per action."""
    n_a, _, o2, _, m2 = w.shape
    d2 = rng.integers(0, m2, (n_a, starts, o2))
    d2[:, 0] = 0
    w1 = w.transpose(0, 1, 3, 2, 4)[:, None]  # (A, 1, O1, M1, O2, M2)
    w2 = w.transpose(0, 2, 4, 1, 3)[:, None]  # (A, 1, O2, M2, O1, M1)
    value = np.full((n_a, starts), -np.inf)
    for _ in range(ALTERNATIONS):
        u1 = np.take_along_axis(w1, d2[:, :, None, None, :, None], axis=-1)
        d1 = u1[..., 0].sum(axis=-1).argmax(axis=-1)  # (A, K, O1)
        u2 = np.take_along_axis(w2, d1[:, :, None, None, :, None], axis=-1)
        u2 = u2[..., 0].sum(axis=-1)  # (A, K, O2, M2)
        new_d2, new_value = u2.argmax(axis=-1), u2.max(axis=-1).sum(axis=-1)
        stable = np.array_equal(new_d2, d2)
        d2, value = new_d2, new_value
        if stable:
            break
    k = value.argmax(axis=1)
    rows = np.arange(n_a)
    return value[rows, k], [d1[rows, k], d2[rows, k]]


@dataclass(frozen=True)
class BoundedDP(Planner):
    """Args: model, horizon, discount (from the CLI: the planner role), max_trees
    (trees kept per agent and step: the controller's width), points_per_tree (belief
    points sampled per kept tree), heuristics (the rollout portfolio, from
    ``HEURISTICS``), restarts (DP runs per trial, each one evaluated controller;
    null: the run's budget), tolerance (h = inf: the truncation's tail),
    exact_assignments (enumerate an agent's sub-tree choices up to this many),
    alternation_starts (starts of the alternating maximization otherwise), sweeps
    (node-by-node best-response sweeps over the kept trees, node_sweeps.py; 0:
    none), pair_sweeps (then sweeps of joint node pairs, pair_sweeps.py; 0: none),
    periods (also the DP over 1..periods steps, repeated: a periodic
    controller; 0: none), quiet (from the command: no progress line)."""

    model: TabularDecPOMDP = field(repr=False)
    horizon: float
    discount: float = 1.0
    max_trees: int = 5
    points_per_tree: int = 3
    heuristics: tuple[str, ...] = HEURISTICS
    restarts: int | None = 3
    tolerance: float = 0.1
    exact_assignments: int = 4096
    alternation_starts: int = 4
    sweeps: int = 10
    pair_sweeps: int = 10
    periods: int = 3
    segments: int = 5
    best_response_cells: int = 10_000_000
    quiet: bool = False

    searches = WEIGHTS  # the layered controller's entries (policy=layered)
    display_name = "bounded DP"
    takes_quiet = True  # a progress line over the DP steps of each run
    memory_key = "max_trees"  # what its memory grows with (the size refusal names it)
    budget_hint = (
        ": optimizer.restarts DP runs (optimizer.restarts=null gives the run's "
        "evaluations instead)"
    )

    def __post_init__(self) -> None:
        if self.model.n_agents != 2:
            raise ValueError(
                f"bounded_dp plans for 2 agents; the model has {self.model.n_agents}"
            )
        for name in ("max_trees", "points_per_tree", "exact_assignments",
                     "alternation_starts"):
            check_positive(name, getattr(self, name), integer=True)
        for name in ("sweeps", "pair_sweeps", "periods", "segments",
                     "best_response_cells"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {value!r}")
        check_positive("tolerance", self.tolerance)
        if self.restarts is not None:
            check_positive("restarts", self.restarts, integer=True)
        heuristics = tuple(self.heuristics)
        unknown = sorted(set(heuristics) - set(HEURISTICS))
        if not heuristics or unknown:
            raise ValueError(
                f"heuristics must be a non-empty list from {list(HEURISTICS)}, "
                f"got {list(heuristics)}"
            )
        object.__setattr__(self, "heuristics", heuristics)

    @property
    def evaluation_budget(self) -> int | None:
        return self.restarts

    @property
    def policy(self) -> LayeredPolicy:
        """The controllers it proposes (policy=layered sized by its YAML)."""
        m = self.model
        layers = layers_for(m, self.horizon, self.discount, self.tolerance)
        return LayeredPolicy(m.n_actions, m.n_observations, layers, self.max_trees,
                             self.tolerance)

    @cached_property
    def evaluator(self) -> LayeredEvaluator:
        return LayeredEvaluator(self.model, self.horizon, self.discount)

    def check_params(self, n_params: int) -> None:
        policy = self.policy
        if n_params != policy.n_params:
            raise ValueError(
                f"bounded_dp proposes layered controllers (policy=layered) of "
                f"{policy.layers} layers x {self.max_trees} nodes ({policy.n_params} "
                f"parameters), got {n_params}: leave policy.width and "
                "policy.tolerance to the planner's max_trees and tolerance"
            )

    def largest_batch(self, n_params: int) -> int:
        return 1

    def memory_estimate(self, n_params: int) -> float:
        """One layer's point backup (w tables of every belief point, the exact
        enumeration's chunk), the layers' values, the rollouts' beliefs, the
        exact values of one run's candidate controllers (the evaluator's gather of
        the next layer's values, (P, M^2, JO, S), and its products) and, at a
        finite h, a best response's largest belief expansion (with its copies)."""
        m, width = self.model, self.max_trees
        layers = self.policy.layers
        points = width * self.points_per_tree
        s, a, jo = m.n_states, m.n_joint_actions, m.n_joint_observations
        backup = points * a * (s * jo + jo * width**2) + 4 * CHUNK
        kept = layers * width**2 * s + width**2 * s * (jo + 2)
        beliefs = len(self.heuristics) * points * layers * s
        responses = 3 * self.best_response_cells if self.finite else 0
        candidates = 2 + min(self.periods, max(layers - 1, 0)) * 2
        values = candidates * width**2 * s * (jo + 3)
        return FLOAT * (backup + kept + beliefs + responses + values + 4 * n_params)

    # -- ask / tell ------------------------------------------------------------------
    def init(self, n_params: int, rng: np.random.Generator) -> BoundedDPState:
        self.check_params(n_params)
        return BoundedDPState(np.zeros(n_params), -np.inf, 0)

    def ask(self, state: BoundedDPState, rng: np.random.Generator):
        """One DP run's controller, (1, n_params): the DP over all L layers, over
        1..``periods`` steps repeated (a periodic controller), or the best
        concatenation of DPs over 1..``segments`` steps (finite h), whichever
        closed controller is worth most, then improved by the node sweeps, the
        pair sweeps and the exact best responses."""
        incumbent = None if state.iteration == 0 else state.best_position
        n_layers = self.policy.layers
        periods = range(1, min(self.periods, n_layers - 1) + 1)
        bar = self.progress_bar(state, n_layers + sum(periods) * len(
            self.period_evaluators))
        with bar:
            plans = {n_layers: self.plan_arrays(rng, incumbent, n_layers,
                                                self.evaluator, bar)}
            found = [plans[n_layers]]
            for period in periods:
                for ev in self.period_evaluators:
                    planned = self.plan_arrays(rng, incumbent, period, ev, bar)
                    if ev is self.evaluator:  # the segments' plans too
                        plans[period] = planned
                    found.append(repeated(planned, n_layers))
            if self.finite and self.segments:
                found.append(self.segmented(rng, incumbent, plans))
            params = np.stack([self.policy.encode(*c) for c in found])
            ev = self.evaluator
            actions, moves = found[int(np.argmax(ev.values(
                *self.policy.decode(params))))]
            bar.set_postfix_str(f"sweeps, best so far {state.best_fitness:.6g}")
            for _ in range(self.sweeps):
                if not sweep(ev, actions, moves):
                    break
            bar.set_postfix_str(f"pair sweeps, best so far {state.best_fitness:.6g}")
            for _ in range(self.pair_sweeps):
                if not pair_sweep(ev, actions, moves, lambda w: self.assign(w, rng)):
                    break
            actions, moves = self.polish(ev, actions, moves)
        planned = float(layer_values(ev, actions, moves)[0][0] @ self.model.start)
        return self.policy.encode(actions, moves)[None], replace(
            state, planned_value=planned
        )

    def progress_bar(self, state: BoundedDPState, total: int):
        """tqdm over one run's DP steps (hidden when ``quiet`` or off a terminal),
        the run and the best value so far in its line."""
        from tqdm.auto import tqdm  # here: not on the command's start-up path

        runs = f"/{self.restarts}" if self.restarts is not None else ""
        # The best so far is in the first line drawn: a fast run may never redraw.
        best = (f"best so far {state.best_fitness:.6g}"
                if np.isfinite(state.best_fitness) else None)
        return tqdm(total=total, desc=f"DP run {state.iteration + 1}{runs}",
                    unit="step", leave=False, postfix=best,
                    disable=True if self.quiet else None)

    @property
    def finite(self) -> bool:
        return not math.isinf(self.horizon)

    def polish(self, ev: LayeredEvaluator, actions, moves):
        """The controller after exact alternating best responses (finite h; it
        never loses value), or as it is where they are off or refused."""
        if not (self.finite and self.best_response_cells):
            return actions, moves
        done = alternate(ev, actions, moves, self.best_response_cells)
        if done.too_large:
            log.info("bounded_dp: a best response at %d steps needs more than "
                     "best_response_cells (%d) belief entries; skipped",
                     ev.horizon, self.best_response_cells)
        return done.actions, done.moves

    def segmented(self, rng: np.random.Generator, incumbent, plans: dict):
        """(actions, moves) of the best concatenation (segments.py) of the DP over
        p = 1..``segments`` steps from the start (``plans``: those planned already,
        steps -> (actions, moves)), each plan polished first."""
        polished, values = {}, {}
        for p in range(1, min(self.segments, self.policy.layers) + 1):
            if p not in plans:
                plans[p] = self.plan_arrays(rng, incumbent, p, self.evaluator)
            ev = LayeredEvaluator(self.model, p, self.discount)
            polished[p] = self.polish(ev, *plans[p])
            values[p] = float(ev.values(*[[x[None] for x in part]
                                          for part in polished[p]])[0])
        return concatenate(polished, best_split(values, self.policy.layers,
                                                self.discount))

    @cached_property
    def period_evaluators(self) -> list[LayeredEvaluator]:
        """The backups of a periodic controller's DP: at the run's gamma, and
        undiscounted where gamma < 1 (within a short period the discount is mostly
        a bias towards acting now: Dec-Tiger's listen-listen-open trees are best at
        gamma = 1 but not at 0.9; the closed controllers are then valued exactly)."""
        out = [self.evaluator]
        if self.discount < 1.0:
            out.append(LayeredEvaluator(self.model, self.horizon, 1.0))
        return out

    def plan_arrays(self, rng: np.random.Generator, incumbent, steps: int,
                    ev: LayeredEvaluator, bar=None):
        """(actions (steps, M), moves (steps, M, O_i)) per agent: the kept trees of a
        DP over ``steps`` steps with ``ev``'s backups."""
        layers = self.plan(rng, incumbent, steps, ev, bar)
        actions = [np.stack([x.actions[i] for x in layers]) for i in range(2)]
        moves = [np.stack([x.moves[i] for x in layers]) for i in range(2)]
        return actions, moves

    def tell(self, state: BoundedDPState, candidates: np.ndarray, fitness: np.ndarray):
        state = keep_best(state, candidates, fitness)
        return replace(state, iteration=state.iteration + 1)

    # -- the DP ----------------------------------------------------------------------
    def plan(self, rng: np.random.Generator, incumbent, n_layers: int,
             ev: LayeredEvaluator, bar=None) -> list[Layer]:
        """The kept trees of ``n_layers`` steps, the last step's first built (a
        step of ``bar`` per layer)."""
        width = self.max_trees
        beliefs = self.belief_points(rng, incumbent, n_layers)  # per step (B, S)
        v = np.zeros((width**2, self.model.n_states))
        layers: list[Layer] = []
        for t in range(n_layers - 1, -1, -1):
            points = beliefs[t][:1] if t == 0 else beliefs[t]
            layer = self.backup_layer(ev, points, v, rng)
            layers.append(layer)
            v = layer.values
            if bar is not None:
                bar.update()
        return layers[::-1]

    def backup_layer(self, ev: LayeredEvaluator, points: np.ndarray, v_next,
                     rng) -> Layer:
        """The trees kept at one step: the best joint tree at each belief point in
        turn, each agent's tree added unless already there or the layer is full."""
        m, width = self.model, self.max_trees
        trees: list[list[tuple]] = [[], []]
        for belief in points:
            actions, deltas = self.best_joint_tree(belief, v_next, rng, ev)
            for i in range(2):
                tree = (actions[i], tuple(deltas[i]))
                if tree not in trees[i] and len(trees[i]) < width:
                    trees[i].append(tree)
            if min(len(t) for t in trees) == width:
                break
        acts, moves = [], []
        for i, kept in enumerate(trees):
            kept = kept + [kept[0]] * (width - len(kept))  # padding: never reached
            acts.append(np.array([a for a, _ in kept], dtype=np.int64))
            moves.append(np.array([d for _, d in kept], dtype=np.int64).reshape(
                width, m.n_observations[i]))
        ja, jnext = ev.joint_nodes([a[None] for a in acts], [d[None] for d in moves])
        values = ev.backup(ja, jnext, v_next[None])[0]
        return Layer(acts, moves, values)

    def value_tables(self, belief: np.ndarray, v_next: np.ndarray):
        """(r (A,), w (A, O1, O2, M1, M2)) at ``belief``: immediate rewards and the
        value table of the module docstring."""
        m, width = self.model, self.max_trees
        ev = self.evaluator
        reached = np.stack(
            [ev.after_action(belief[None], a)[0] for a in range(m.n_joint_actions)]
        )  # (A, S')
        weighted = (reached[:, :, None] * m.O).transpose(0, 2, 1)  # (A, O, S')
        w = weighted @ v_next.T  # (A, O, Q)
        o1, o2 = m.n_observations
        return belief @ m.R, w.reshape(len(reached), o1, o2, width, width)

    def best_joint_tree(self, belief: np.ndarray, v_next: np.ndarray, rng,
                        ev: LayeredEvaluator | None = None):
        """((a_1, a_2), [delta_1 (O1,), delta_2 (O2,)]) of the best joint tree at
        ``belief`` over the next layer's kept trees (``ev``'s discount: the run's
        by default)."""
        gamma = (ev or self.evaluator).discount
        r, w = self.value_tables(belief, v_next)
        value, deltas = self.assign(w, rng)
        ja = int(np.argmax(r + gamma * value))
        acts = self.model.joint_action_components[ja]
        return (int(acts[0]), int(acts[1])), [d[ja] for d in deltas]

    def assign(self, w: np.ndarray, rng: np.random.Generator):
        """(value (A,), [delta_1, delta_2]) of the assignment over w (A, O1, O2,
        M1, M2): exact up to ``exact_assignments`` choices, else alternating."""
        found = assignment_compiled(w, self.exact_assignments)
        if found is None:
            found = assignment_alternating(w, self.alternation_starts, rng)
        return found

    # -- belief points ---------------------------------------------------------------
    def mdp_q(self, n_layers: int) -> np.ndarray:
        """(L, S, A) Q_t of the fully observable MDP with L - t steps to go."""
        m = self.model
        q = np.zeros((n_layers, m.n_states, m.n_joint_actions))
        v = np.zeros(m.n_states)
        for t in range(n_layers - 1, -1, -1):
            q[t] = m.R + self.discount * np.stack([tb @ v for tb in m.T_blocks], axis=1)
            v = q[t].max(axis=1)
        return q

    def belief_points(self, rng: np.random.Generator, incumbent, n_layers) -> list:
        """Per step, up to B = max_trees x points_per_tree distinct beliefs (B, S):
        ``ROLLOUTS`` x B sampled runs per heuristic, interleaved, each belief kept
        unless within ``DISTINCT`` (L1) of one kept before (the policy heuristic only
        with an incumbent)."""
        points = self.max_trees * self.points_per_tree
        used = [h for h in self.heuristics if h != "policy" or incumbent is not None]
        if not used:
            used = ["random"]
        runs = [
            self.rollouts(h, ROLLOUTS * points, n_layers, rng, incumbent) for h in used
        ]
        mixed = np.stack(runs, axis=2).reshape(n_layers, -1, self.model.n_states)
        return [distinct(candidates, points) for candidates in mixed]

    def rollouts(self, heuristic: str, count: int, n_layers: int,
                 rng: np.random.Generator, incumbent) -> np.ndarray:
        """(L, 3 count, S) beliefs of ``count`` sampled runs of ``heuristic``, per run
        the belief given the joint actions and the joint observations so far, then
        given agent 0's observations only, then agent 1's (what one agent knows:
        trees that act on their own observations are best at those)."""
        m = self.model
        beliefs = np.tile(m.start, (3, count, 1))  # joint view, agent 0, agent 1
        state = rng.choice(m.n_states, size=count, p=m.start)
        out = np.empty((n_layers, count, 3, m.n_states))
        if heuristic == "mdp":
            q = self.mdp_q(n_layers)
        if heuristic == "policy":
            actions, moves = self.policy.decode(incumbent[None])
            nodes = np.zeros((2, count), dtype=np.int64)
        observation = m.O.reshape(m.n_joint_actions, m.n_states, *m.n_observations)
        for t in range(n_layers):
            out[t] = beliefs.transpose(1, 0, 2)
            if t == n_layers - 1:
                break
            if heuristic == "mdp":
                ja = q[t][state].argmax(axis=1)
            elif heuristic == "random":
                ja = rng.integers(0, m.n_joint_actions, count)
            else:
                ja = (actions[0][0, t, nodes[0]] * m.n_actions[1]
                      + actions[1][0, t, nodes[1]])
            nxt = np.empty(count, dtype=np.int64)
            reached = np.empty_like(beliefs)
            for a in np.unique(ja):
                sel = ja == a
                block = m.T_blocks[a]
                for view in range(3):
                    reached[view, sel] = (block.T @ beliefs[view, sel].T).T
                nxt[sel] = sample_rows(block[state[sel]].toarray(), rng)
            jo = sample_rows(m.O[ja, nxt], rng)
            obs = m.joint_observation_components[jo]
            likelihood = (m.O[ja, :, jo],
                          observation[ja, :, obs[:, 0], :].sum(axis=-1),
                          observation[ja, :, :, obs[:, 1]].sum(axis=-1))
            for view in range(3):
                b = reached[view] * likelihood[view]
                beliefs[view] = b / b.sum(axis=1, keepdims=True)
            state = nxt
            if heuristic == "policy":
                for i in range(2):
                    nodes[i] = moves[i][0, t, nodes[i], obs[:, i]]
        return out.reshape(n_layers, 3 * count, m.n_states)


def repeated(plan: tuple[list, list], n_layers: int) -> tuple[list, list]:
    """A plan's layers repeated over ``n_layers`` layers (a leaf's moves go to the
    root): a periodic controller."""
    repeat = np.arange(n_layers) % plan[0][0].shape[0]
    return [a[repeat] for a in plan[0]], [mv[repeat] for mv in plan[1]]


def sample_rows(probabilities: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One index per row of ``probabilities`` (n, K), by inverse CDF."""
    cumulative = np.cumsum(probabilities, axis=1)
    u = rng.random(len(probabilities)) * cumulative[:, -1]
    index = (cumulative <= u[:, None]).sum(axis=1)
    return np.minimum(index, probabilities.shape[1] - 1)


def distinct(candidates: np.ndarray, count: int) -> np.ndarray:
    """The first ``count`` rows of ``candidates`` (n, S) no closer than
    ``DISTINCT`` (L1) to an earlier kept row, in order."""
    kept = [candidates[0]]
    for belief in candidates[1:]:
        if len(kept) == count:
            break
        if np.abs(np.array(kept) - belief).sum(axis=1).min() > DISTINCT:
            kept.append(belief)
    return np.array(kept)
