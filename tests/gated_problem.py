"""A Tiger whose run stops at a known trial, so a kill lands there (resume tests).

With ``GATE_AFTER=<n>`` in the environment, the evaluation after the first n waits
until the process is killed; without it, GatedTiger is PaperTiger. A run with
``iterations=k`` and ``n_jobs=1`` thus finishes exactly n / k trials, then hangs. A
SLURM job that was requeued (``SLURM_RESTART_COUNT`` set) is not gated: it finishes.
"""

import os
import time
from dataclasses import dataclass

from pso_decpomdp.problems.tiger import PaperTiger

_calls = [0]


@dataclass(frozen=True)
class GatedTiger(PaperTiger):
    def evaluate(self, policy, params, rng):
        gate = os.environ.get("GATE_AFTER")
        if gate is not None and not os.environ.get("SLURM_RESTART_COUNT"):
            _calls[0] += 1
            while _calls[0] > int(gate):
                time.sleep(0.01)  # interruptible: a signal's handler runs here
        return super().evaluate(policy, params, rng)
