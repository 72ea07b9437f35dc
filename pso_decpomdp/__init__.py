"""decpomdp-pso: PSO over decentralized feed-forward policies for Dec-POMDPs.

Mazurowski & Zurada, "Solving Multi-agent Control Problems Using Particle Swarm
Optimization", IEEE Swarm Intelligence Symposium 2007.

The Python API (pso_decpomdp/api.py, docs/api.md) is exported here and imported on
first use, so ``import pso_decpomdp`` stays light: ``run``, ``build``, ``compose``,
``evaluate``, ``load_problem``, ``read_results``, and the ``Result``, ``Setup`` and
``ConfigError`` classes.
"""

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "Result",
    "Setup",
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


def __dir__() -> list[str]:
    # Tab completion lists the API before it is imported.
    return sorted(set(globals()) | API)
