"""Best responses node by node on a layered controller of two agents (JESP-style).

With agent j's controller fixed, every node of agent i in layer t is reached by its
own distribution rho(s, q_j) of (state, the other's node), the occupancy of the
layers above. Its choice of action a and next node per observation delta then
adds

    sum_{s, q_j} rho(s, q_i, q_j) [R(s, a a_j(q_j)) + gamma sum_s' T(s' | s, a)
        sum_o O(o | a, s') V_{t+1}(s', delta(o_i), next_j(q_j, o_j))]

to the value, separately per node, and given a the best delta takes the best next
node per own observation: an exact maximization. A sweep goes down the layers
(occupancies from the layers already changed, values V_{t+1} of the layers below,
not changed yet), each layer agent after agent, and never makes the controller
worse; a node changes only when it gains more than ``GAIN``. It turns the trees
bounded DP kept at its belief points into a joint controller where each node is a
best response at the distribution that really reaches it.

Values are the finite-horizon ones of the L layers (0 below the last: at h = inf
the truncated value; the closing moves are not revised).
"""

from __future__ import annotations

import numpy as np

from pso_decpomdp.dpomdp.evaluation.layered import LayeredEvaluator

GAIN = 1e-9  # a node's choice must gain this much (relative to max|R|) to change


def layer_values(ev: LayeredEvaluator, actions: list, moves: list) -> list:
    """Per layer t, V_t (Q, S) of its joint nodes (Q = M^2), from the bottom (0)."""
    n_layers, width = actions[0].shape[0], actions[0].shape[1]
    v = np.zeros((width**2, ev.model.n_states))
    out = [None] * n_layers
    for t in range(n_layers - 1, -1, -1):
        ja, jnext = ev.joint_nodes([a[t][None] for a in actions],
                                   [m[t][None] for m in moves])
        v = ev.backup(ja, jnext, v[None])[0]
        out[t] = v
    return out


def forward(ev: LayeredEvaluator, actions: list, moves: list, t: int, rho):
    """The occupancy (S, Q) of layer t + 1 from layer t's ``rho`` (S, Q)."""
    m = ev.model
    ja, jnext = ev.joint_nodes([a[t][None] for a in actions],
                               [mv[t][None] for mv in moves])
    ja, jnext = ja[0], jnext[0]  # (Q,), (Q, JO)
    out = np.zeros_like(rho)
    for q in np.flatnonzero(rho.sum(axis=0) > 0):
        reached = ev.after_action(rho[:, q][None], ja[q])[0]  # (S',)
        weights = reached[:, None] * m.O[ja[q]]  # (S', JO)
        np.add.at(out.T, jnext[q], weights.T)
    return out


def choice_tables(ev: LayeredEvaluator, actions, moves, t: int, agent: int, rho,
                  v_next):
    """(reward (A_i, M_i), u (A_i, M_i, O_i, M_i')) of agent ``agent``'s nodes of
    layer t with the other agent's choices fixed: a node taking action a and moving
    to q' on o_i adds reward[a, q] + gamma sum_o_i u[a, q, o_i, q'] to the value at
    the occupancy ``rho`` (S, Q) (every co-occurring node of the other agent)."""
    m = ev.model
    width = actions[0].shape[1]
    other = 1 - agent
    n_obs = m.n_observations[agent]
    # rho and V with the responding agent's node first: (S, M_i, M_j), (M_i', M_j', S')
    occupancy = rho.reshape(-1, width, width)
    values = v_next.reshape(width, width, -1)
    observation = m.O.reshape(m.n_joint_actions, m.n_states, *m.n_observations)
    if agent == 1:
        occupancy = occupancy.transpose(0, 2, 1)
        values = values.transpose(1, 0, 2)
        observation = observation.transpose(0, 1, 3, 2)
    their_action = actions[other][t]  # (M_j,)
    # V'(s', q_i', next_j(q_j, o_j)): (M_j, S', O_j, M_i')
    ahead = values[:, moves[other][t], :].transpose(1, 3, 2, 0)
    n_act = m.n_actions[agent]
    rewards = np.empty((n_act, width))
    tables = np.empty((n_act, width, n_obs, width))
    # z[j, s', o_i, q_i'] = sum_o_j O(o | a, s') V'(s', q_i', next_j(q_j, o_j))
    for a in range(n_act):
        ja = a * m.n_actions[1] + their_action if agent == 0 else (
            their_action * m.n_actions[1] + a)
        rewards[a] = np.einsum("sij,sj->i", occupancy, m.R[:, ja])
        after = np.stack([ev.after_action(occupancy[:, :, j].T, ja[j])
                          for j in range(width)], axis=1)  # (M_i, M_j, S')
        z = observation[ja] @ ahead  # (M_j, S', O_i, M_i')
        tables[a] = (after.reshape(width, -1) @ z.reshape(-1, n_obs * width)).reshape(
            width, n_obs, width)  # (M_i, O_i, M_i')
    return rewards, tables


def respond(ev: LayeredEvaluator, actions, moves, t: int, agent: int, rho, v_next):
    """Agent ``agent``'s best choice at every reached node of layer t; returns the
    number of nodes changed (actions and moves are updated in place)."""
    m, gamma = ev.model, ev.discount
    width = actions[0].shape[1]
    n_obs = m.n_observations[agent]
    occupancy = rho.reshape(-1, width, width)
    reached = occupancy.sum(axis=(0, 2 - agent)) > 0  # (M_i,)
    if not reached.any():
        return 0
    rewards, tables = choice_tables(ev, actions, moves, t, agent, rho, v_next)
    n_act = m.n_actions[agent]
    scores = np.empty((n_act, width))
    choices = np.empty((n_act, width, n_obs), dtype=np.int64)
    current = np.zeros(width)
    mine, delta = actions[agent][t], moves[agent][t]
    for a in range(n_act):
        reward, u = rewards[a], tables[a]
        choices[a] = u.argmax(axis=2)
        scores[a] = reward + gamma * u.max(axis=2).sum(axis=1)
        now = mine == a  # the nodes whose current action is a: their current score
        picked = np.take_along_axis(u[now], delta[now][:, :, None], axis=2)
        current[now] = reward[now] + gamma * picked[..., 0].sum(axis=1)
    best = scores.argmax(axis=0)
    gain = scores[best, np.arange(width)] - current
    tolerance = GAIN * max(1.0, float(np.abs(m.R).max()))
    change = reached & (gain > tolerance)
    actions[agent][t][change] = best[change]
    moves[agent][t][change] = choices[best[change], np.flatnonzero(change)]
    return int(change.sum())


def down_layers(ev: LayeredEvaluator, actions: list, moves: list):
    """(t, rho_t (S, Q), V_{t+1} (Q, S)) of a sweep, layer after layer: the values of
    the layers below as they were before it, the occupancy from the layers above as
    the caller has changed them since."""
    m = ev.model
    n_layers, width = actions[0].shape[0], actions[0].shape[1]
    values = layer_values(ev, actions, moves)
    rho = np.zeros((m.n_states, width**2))
    rho[:, 0] = m.start
    zero = np.zeros_like(values[0])
    for t in range(n_layers):
        yield t, rho, values[t + 1] if t + 1 < n_layers else zero
        if t + 1 < n_layers:
            rho = forward(ev, actions, moves, t, rho)


def sweep(ev: LayeredEvaluator, actions: list, moves: list) -> int:
    """One sweep down the layers (both agents per layer); nodes changed."""
    changed = 0
    for t, rho, v_next in down_layers(ev, actions, moves):
        for agent in (0, 1):
            changed += respond(ev, actions, moves, t, agent, rho, v_next)
    return changed
