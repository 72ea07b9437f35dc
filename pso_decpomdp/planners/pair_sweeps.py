"""Joint best responses of node pairs on a layered controller of two agents.

A node sweep (node_sweeps.py) changes one agent's node at a time, so it stops where
the agents must change together (box pushing: one agent pushing the large box alone
is penalised, both together are paid). Here node x of agent 1 and node y of agent 2
of layer t change at once: with every other node fixed, layer t's value at its
occupancy rho (S, x', y') is

    J(c_x, c_y) + sum_{y' != y} F_x(c_x; y') + sum_{x' != x} F_y(c_y; x') + const,

J the value of joint node (x, y) at its own occupancy rho(., x, y) (a joint
action and a next node per observation of each agent: PBPG's assignment over the
table w(o_1, o_2, q_1', q_2') of bounded_dp.py at that belief), the F terms one
agent's choice against the other's fixed nodes (node_sweeps.choice_tables less the
(x, y) term). The F terms are unary in the assignment (a next node for one
observation of one agent), so they fold into w and the same exact assignment
(or alternating maximization) maximizes over both nodes' choices at once: a
neighbourhood that contains both single-node steps. A pair changes only when it
gains more than node_sweeps.GAIN; values are the layers' finite ones, as there.
Pairs whose discounted occupancy gamma^t rho(x, y) is below ``PAIR_MASS`` are left
to the node sweeps: their change moves the value by that weight times a node's
range of values, and there are M^2 pairs per layer (Mars: a sweep's time).
"""

from __future__ import annotations

import numpy as np

from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator
from pso_decpomdp.planners.node_sweeps import GAIN, choice_tables, down_layers

PAIR_MASS = 1e-3  # pairs reached with less discounted probability are skipped


def pair_table(ev: LayeredEvaluator, belief: np.ndarray, v_next: np.ndarray):
    """(r (JA,), w (JA, O1, O2, M1', M2')) at the (unnormalized) ``belief``: the
    joint node's reward and next-step values per observation and next nodes."""
    m = ev.model
    o1, o2 = m.n_observations
    width = round(np.sqrt(v_next.shape[0]))
    dense = ev.dense_transitions
    if dense is not None:
        reached = belief @ dense  # (JA, S')
    else:
        reached = np.concatenate([ev.after_action(belief[None], a)
                                  for a in range(m.n_joint_actions)])
    weighted = (reached[:, :, None] * m.O).transpose(0, 2, 1)  # (JA, JO, S')
    w = weighted @ v_next.T  # (JA, JO, Q')
    return belief @ m.R, w.reshape(m.n_joint_actions, o1, o2, width, width)


def improve_pair(ev: LayeredEvaluator, actions, moves, t: int, x: int, y: int, rho,
                 v_next, tables, assign) -> bool:
    """Give nodes x (agent 1) and y (agent 2) of layer t their best joint choice
    given every other node; True if they changed (in place). ``tables``: both
    agents' ``choice_tables`` of the layer as it is; ``assign(w)``: the planner's
    (value (JA,), [delta_1, delta_2]) of a table w."""
    m, gamma = ev.model, ev.discount
    width = actions[0].shape[1]
    n1, n2 = m.n_actions
    o1, o2 = m.n_observations
    belief = rho.reshape(-1, width, width)[:, x, y]
    r, w = pair_table(ev, belief, v_next)
    (reward1, u1), (reward2, u2) = tables
    ax, ay = int(actions[0][t][x]), int(actions[1][t][y])
    dx, dy = moves[0][t][x], moves[1][t][y]
    w5 = w.reshape(n1, n2, o1, o2, width, width)
    # the (x, y) term at the other's current choice, taken out of each unary table
    f1 = u1[:, x] - w5[:, ay, :, np.arange(o2), :, dy].sum(axis=0)  # (A1, O1, M1')
    f2 = u2[:, y] - w5[ax, :, np.arange(o1), :, dx, :].sum(axis=0)  # (A2, O2, M2')
    g1 = reward1[:, x] - r.reshape(n1, n2)[:, ay]  # (A1,)
    g2 = reward2[:, y] - r.reshape(n1, n2)[ax, :]  # (A2,)
    folded = (w5 + f1[:, None, :, None, :, None] / o2
              + f2[None, :, None, :, None, :] / o1).reshape(w.shape)
    value, deltas = assign(folded)
    total = r + (g1[:, None] + g2[None, :]).ravel() + gamma * value
    now = ax * n2 + ay
    current = r[now] + g1[ax] + g2[ay] + gamma * folded[
        now, np.arange(o1)[:, None], np.arange(o2)[None, :], dx[:, None], dy[None, :]
    ].sum()
    best = int(np.argmax(total))
    if total[best] - current <= GAIN * max(1.0, float(np.abs(m.R).max())):
        return False
    actions[0][t][x], actions[1][t][y] = divmod(best, n2)
    moves[0][t][x], moves[1][t][y] = deltas[0][best], deltas[1][best]
    return True


def pair_sweep(ev: LayeredEvaluator, actions: list, moves: list, assign) -> int:
    """One sweep down the layers trying every node pair of each layer reached
    with discounted probability ``PAIR_MASS`` or more (the most occupied first);
    pairs changed."""
    width = actions[0].shape[1]
    changed = 0
    for t, rho, v_next in down_layers(ev, actions, moves):
        mass = rho.sum(axis=0)
        tables = None
        for q in np.argsort(-mass, kind="stable"):
            if mass[q] <= 0 or ev.discount**t * mass[q] < PAIR_MASS:
                break
            if tables is None:
                tables = [choice_tables(ev, actions, moves, t, i, rho, v_next)
                          for i in (0, 1)]
            x, y = divmod(int(q), width)
            if improve_pair(ev, actions, moves, t, x, y, rho, v_next, tables, assign):
                changed += 1
                tables = None
    return changed
