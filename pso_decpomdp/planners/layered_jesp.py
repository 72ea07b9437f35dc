"""Exact alternating best responses on a layered controller of two agents.

JESP (Nair et al. 2003) with the other agent's layered controller fixed: agent j's
actions and moves are functions of its node, so agent i faces a POMDP whose hidden
state at step t is (s, q_j), q_j agent j's node in layer t. Its exact best response
is a DP over every belief b(s, q_j) agent i can reach from the start (all own
action and observation sequences), equal beliefs merged (``MERGE`` decimals):

    V_t(b) = max_a [ r(b, a) + gamma sum_o P(o | b, a) V_{t+1}(b_{a,o}) ],

with r(b, a) = sum_{s, q_j} b(s, q_j) R(s, a a_j(q_j)). Following the maximizing
actions from the start gives a policy tree; its identical subtrees merged (same
action, same subtree per observation, bottom-up) it is a layered controller of the
width it needs. Node sweeps (node_sweeps.py) are best responses within the kept
nodes; this one may use any number of nodes, so it fixes what bounded DP's belief
points missed (Dec-Tiger: the trees that open a door only when an agent's own
observations agree are best at no sampled belief).

A response is refused (the controller stays) when expanding a layer's beliefs
would take more than ``max_cells`` entries (beliefs x A_i x O_i x S x M), or its
controller more nodes per layer than the width. ``alternate`` takes the agents in
turn from a controller until neither gains; a response is taken only when it
gains, so the value never drops. Finite horizons only (L layers = h steps). The
readable reference is layered_jesp_reference.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator

MERGE = 10  # beliefs equal to this many decimals are one belief
GAIN = 1e-9  # a response must gain this much (relative to max|R|) to be taken


@dataclass(frozen=True)
class BeliefLevel:
    """One step of agent i's reachable beliefs: beliefs (n, S, M) over (s, q_j),
    rewards r (n, A_i), and per own (action, observation) the probability P
    (n, A_i, O_i) and the next level's belief index (n, A_i, O_i), -1 where P = 0."""

    beliefs: np.ndarray
    rewards: np.ndarray
    probability: np.ndarray
    child: np.ndarray


def their_joint_actions(ev: LayeredEvaluator, agent: int, other_actions) -> np.ndarray:
    """(A_i, M) joint action of own action a and the other's node's action."""
    n_actions = ev.model.n_actions
    own = np.arange(n_actions[agent])[:, None]
    theirs = np.asarray(other_actions)[None, :]
    return own * n_actions[1] + theirs if agent == 0 else theirs * n_actions[1] + own


def observation_split(ev: LayeredEvaluator, agent: int) -> np.ndarray:
    """(JA, S', O_i, O_j) O(o | a, s') with the responding agent's observation first."""
    m = ev.model
    observation = m.O.reshape(m.n_joint_actions, m.n_states, *m.n_observations)
    return observation if agent == 0 else observation.transpose(0, 1, 3, 2)


def beliefs_levels(ev: LayeredEvaluator, actions: list, moves: list, agent: int,
                   max_cells: int) -> list[BeliefLevel] | None:
    """Agent ``agent``'s reachable beliefs, one level per layer, against the other's
    layered controller (``actions``, ``moves``: per agent (L, M), (L, M, O_i));
    None when expanding a level would take more than ``max_cells`` entries."""
    m, other = ev.model, 1 - agent
    n_layers, width = actions[other].shape
    n_act, n_obs = m.n_actions[agent], m.n_observations[agent]
    observation = observation_split(ev, agent)
    belief = np.zeros((1, m.n_states, width))
    belief[0, :, 0] = m.start
    levels = []
    for t in range(n_layers):
        ja = their_joint_actions(ev, agent, actions[other][t])  # (A_i, M)
        rewards = np.einsum("nsq,sqa->na", belief, m.R[:, ja.T])
        if t + 1 == n_layers:
            empty = np.zeros((len(belief), n_act, n_obs))
            levels.append(BeliefLevel(belief, rewards, empty, empty.astype(np.int64)))
            break
        if len(belief) * n_act * n_obs * m.n_states * width > max_cells:
            return None
        # one-hot of the other's move: (M, O_j, M') per (node, own observation)
        moved = np.eye(width)[moves[other][t]]
        children = np.empty((len(belief), n_act, n_obs, m.n_states, width))
        for a in range(n_act):
            after = np.stack([ev.after_action(belief[:, :, q], ja[a, q])
                              for q in range(width)], axis=1)  # (n, M, S')
            children[:, a] = np.einsum("nqs,qsij,qjp->nisp", after,
                                       observation[ja[a]], moved, optimize=True)
        probability = children.sum(axis=(3, 4))
        flat = children.reshape(-1, m.n_states * width)
        seen = probability.ravel() > 0
        normalized = flat[seen] / probability.ravel()[seen][:, None]
        _, first, inverse = np.unique(normalized.round(MERGE), axis=0,
                                           return_index=True, return_inverse=True)
        child = np.full(flat.shape[0], -1, dtype=np.int64)
        child[seen] = inverse.ravel()
        levels.append(BeliefLevel(belief, rewards, probability,
                                  child.reshape(probability.shape)))
        # each merged belief itself (not its rounding): the first of its class
        belief = normalized[first].reshape(-1, m.n_states, width)
    return levels


def best_actions(levels: list[BeliefLevel], discount: float):
    """Per level the maximizing action of every belief (n,), and V_0 at the start."""
    future = np.zeros(0)
    choice = [None] * len(levels)
    for t in range(len(levels) - 1, -1, -1):
        level = levels[t]
        q = level.rewards.copy()
        if len(future):
            ahead = np.where(level.child >= 0, future[np.maximum(level.child, 0)], 0.0)
            q += discount * (level.probability * ahead).sum(axis=2)
        choice[t] = q.argmax(axis=1)
        future = q.max(axis=1)
    return choice, float(future[0])


def tree_controller(levels: list[BeliefLevel], choice: list, width: int):
    """(actions (L, width), moves (L, width, O_i)) of the best response's policy
    tree with identical subtrees merged, or None when a layer needs more than
    ``width`` nodes. Node 0 of layer 0 is the start; unreached children go to 0."""
    n_layers = len(levels)
    reached = [np.zeros(1, dtype=np.int64)]  # belief indices per layer, on the tree
    for t in range(n_layers - 1):
        kids = levels[t].child[reached[t], choice[t][reached[t]]]  # (n_t, O_i)
        reached.append(np.unique(kids[kids >= 0]))
    n_obs = levels[0].child.shape[2]
    actions = np.zeros((n_layers, width), dtype=np.int64)
    moves = np.zeros((n_layers, width, n_obs), dtype=np.int64)
    node_of = None  # belief index of layer t + 1 -> node there (-1: unreached)
    for t in range(n_layers - 1, -1, -1):
        beliefs = reached[t]
        act = choice[t][beliefs]
        if node_of is None:
            signature = act[:, None]
        else:
            kids = levels[t].child[beliefs, act]
            signature = np.column_stack([act, np.where(kids >= 0, node_of[kids], 0)])
        nodes, node = np.unique(signature, axis=0, return_inverse=True)
        if len(nodes) > width:
            return None
        actions[t, : len(nodes)] = nodes[:, 0]
        if node_of is not None:
            moves[t, : len(nodes)] = nodes[:, 1:]
        node_of = np.full(len(levels[t].beliefs), -1, dtype=np.int64)
        node_of[beliefs] = node.ravel()
    return actions, moves


def best_response(ev: LayeredEvaluator, actions: list, moves: list, agent: int,
                  max_cells: int):
    """(agent's (actions, moves), its exact value) against the other's controller;
    "cells" when the beliefs would take more than ``max_cells`` entries, "width"
    when its controller is wider than the other's."""
    levels = beliefs_levels(ev, actions, moves, agent, max_cells)
    if levels is None:
        return "cells"
    choice, value = best_actions(levels, ev.discount)
    found = tree_controller(levels, choice, actions[agent].shape[1])
    return "width" if found is None else (found, value)


@dataclass(frozen=True)
class Alternation:
    """The controller after alternating best responses, the responses taken, and
    whether one was refused for its belief entries."""

    actions: list
    moves: list
    taken: int
    too_large: bool


def alternate(ev: LayeredEvaluator, actions: list, moves: list, max_cells: int,
              rounds: int = 20) -> Alternation:
    """Best responses agent after agent from (``actions``, ``moves``) until neither
    gains (at most ``rounds`` rounds). The inputs are not changed."""
    actions, moves = [a.copy() for a in actions], [mv.copy() for mv in moves]
    current = float(ev.values([a[None] for a in actions],
                              [mv[None] for mv in moves])[0])
    tolerance = GAIN * max(1.0, float(np.abs(ev.model.R).max()))
    taken, idle, agent, too_large = 0, 0, 0, False
    while idle < 2 and taken < 2 * rounds:
        found = best_response(ev, actions, moves, agent, max_cells)
        too_large |= found == "cells"
        if not isinstance(found, str) and found[1] > current + tolerance:
            (actions[agent], moves[agent]), current = found[0], found[1]
            taken, idle = taken + 1, 1
        else:
            idle += 1
        agent = 1 - agent
    return Alternation(actions, moves, taken, too_large)
