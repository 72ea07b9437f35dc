"""Readable reference of layered_jesp's best response: plain loops, no merging.

Never used by the planner; tests check ``layered_jesp.best_response`` against it
(and both against dp_jesp's best response over the other's history table).
"""

from __future__ import annotations

from collections import defaultdict

from pso_decpomdp.dpomdp.model import TabularDecPOMDP


def best_response_value_reference(
    model: TabularDecPOMDP, actions: list, moves: list, agent: int, discount: float
) -> float:
    """Agent ``agent``'s best value against the other's layered controller
    (``actions``, ``moves``: per agent (L, M), (L, M, O_i)), by recursion over every
    own action and observation from the belief {(s, q_j): probability}."""
    T, O, R = model.dense_T(), model.O, model.R
    other = 1 - agent
    n_layers = len(actions[other])
    o2 = model.n_observations[1]

    def joint_action(own: int, theirs: int) -> int:
        pair = (own, theirs) if agent == 0 else (theirs, own)
        return pair[0] * model.n_actions[1] + pair[1]

    def joint_observation(own: int, theirs: int) -> int:
        pair = (own, theirs) if agent == 0 else (theirs, own)
        return pair[0] * o2 + pair[1]

    def value(t: int, belief: dict) -> float:
        if t == n_layers:
            return 0.0
        best = -float("inf")
        for a in range(model.n_actions[agent]):
            total = 0.0
            children = [defaultdict(float) for _ in range(model.n_observations[agent])]
            for (s, q), p in belief.items():
                ja = joint_action(a, int(actions[other][t][q]))
                total += p * R[s, ja]
                for s2 in range(model.n_states):
                    for o in range(model.n_observations[agent]):
                        for oj in range(model.n_observations[other]):
                            pr = p * T[ja, s, s2] * O[ja, s2, joint_observation(o, oj)]
                            if pr > 0.0 and t + 1 < n_layers:
                                children[o][s2, int(moves[other][t][q][oj])] += pr
            for child in children:
                mass = sum(child.values())
                if mass > 0.0:
                    normalized = {k: v / mass for k, v in child.items()}
                    total += discount * mass * value(t + 1, normalized)
            best = max(best, total)
        return best

    start = {(s, 0): p for s, p in enumerate(model.start) if p > 0.0}
    return value(0, start)
