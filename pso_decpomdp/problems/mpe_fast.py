"""Which MPE2 tasks the numpy arrays play, and the batch that plays each.

``backend=auto`` plays these tasks in numpy (bit for bit the real environment's
numbers) when every keyword argument is one its module reproduces
(``SUPPORTED_KWARGS``: None admits any value the real constructor accepts, a tuple
lists the admitted values); everything else goes through the real environment.
"""

from __future__ import annotations

from typing import Any

from pso_decpomdp.problems import (
    mpe_line,
    mpe_reference,
    mpe_speaker_listener,
    mpe_spread,
)

# env -> (module, batch class)
TASKS = {
    mpe_spread.ENV: (mpe_spread, mpe_spread.SimpleSpreadBatch),
    mpe_reference.ENV: (mpe_reference, mpe_reference.SimpleReferenceBatch),
    mpe_speaker_listener.ENV: (
        mpe_speaker_listener, mpe_speaker_listener.SimpleSpeakerListenerBatch),
    mpe_line.ENV: (mpe_line, mpe_line.SimpleLineBatch),
}


def supports(env: str, env_kwargs: dict[str, Any]) -> bool:
    """Whether the numpy arrays reproduce ``env`` built with ``env_kwargs``."""
    if env not in TASKS:
        return False
    supported = TASKS[env][0].SUPPORTED_KWARGS
    for key, value in env_kwargs.items():
        if key not in supported:
            return False
        allowed = supported[key]
        if allowed is not None and value not in allowed:
            return False
    return True


def make_batch(env: str, env_kwargs: dict[str, Any]):
    """The numpy batch of ``env`` with ``env_kwargs`` (``supports`` must hold)."""
    module, batch = TASKS[env]
    return batch(**{**module.DEFAULTS, **env_kwargs})
