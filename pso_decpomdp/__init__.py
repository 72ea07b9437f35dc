"""decpomdp-pso: PSO over decentralized feed-forward policies for Dec-POMDPs.

Mazurowski & Zurada, "Solving Multi-agent Control Problems Using Particle Swarm
Optimization", IEEE Swarm Intelligence Symposium 2007.

The Python API (pso_decpomdp/api.py) is exported here and imported on first use, so
``import pso_decpomdp`` stays light: ``compose``, ``build``, ``load_problem``,
``run``, ``evaluate`` and ``read_results``.
"""

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "build",
    "compose",
    "evaluate",
    "load_problem",
    "read_results",
    "run",
]
API = frozenset(__all__) - {"__version__"}


def __getattr__(name: str):
    if name in API:
        from pso_decpomdp import api

        return getattr(api, name)
    raise AttributeError(f"module 'pso_decpomdp' has no attribute {name!r}")
