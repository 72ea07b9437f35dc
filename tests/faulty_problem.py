"""A Tiger that raises in some trials, for fault-handling tests (picked by _target_)."""

from dataclasses import dataclass

import numpy as np

from pso_decpomdp.problems.tiger import PaperTiger


@dataclass(frozen=True)
class FaultyTiger(PaperTiger):
    """Each evaluation fails with probability 0.2, drawn from the trial's eval
    stream."""

    def evaluate(self, policy, params, rng):
        if rng.random() < 0.2:
            raise RuntimeError("injected fault")
        return super().evaluate(policy, params, rng)


@dataclass(frozen=True)
class NonFiniteTiger(PaperTiger):
    """Every policy scores NaN: a run of it has no result at all."""

    def evaluate(self, policy, params, rng):
        return np.full(len(params), np.nan)
