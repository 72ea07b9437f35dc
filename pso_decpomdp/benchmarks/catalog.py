"""One row per bundled benchmark: sizes, the file's discount, the published optima and
the model's upper bound at gamma = 0.9, h = inf (dpomdp/bounds.py).

Printed by ``decpomdp-pso-report benchmarks``: the sizes come from each file's header
alone, the bounds from a cache (bound_cache.py), so no model is loaded twice.
"""

from __future__ import annotations

import math
from collections import defaultdict

import pandas as pd

from pso_decpomdp.benchmarks import instances, optima
from pso_decpomdp.benchmarks.bound_cache import cached_bounds
from pso_decpomdp.dpomdp.parser import read_header

# Optima up to this horizon are listed one by one; longer ones are summarized.
LISTED_HORIZONS = 10
# The discount of the infinite-horizon upper bound column (the study's gamma).
INF_DISCOUNT = 0.9


def _optima_text(values: dict[int, float]) -> str:
    if not values:
        return "–"
    short = [
        f"h{h} {v:.10g}" for h, v in sorted(values.items()) if h <= LISTED_HORIZONS
    ]
    long = sorted(h for h in values if h > LISTED_HORIZONS)
    if len(long) > LISTED_HORIZONS:
        short.append(f"h{long[0]}–h{long[-1]} ({len(long)} values)")
    else:
        short += [f"h{h} {values[h]:.10g}" for h in long]
    return ", ".join(short)


def inf_bound(path) -> float:
    """The upper bound of the model in ``path`` at gamma = INF_DISCOUNT, h = inf."""
    from pso_decpomdp.dpomdp.bounds import upper_bound  # scipy: only when computed
    from pso_decpomdp.dpomdp.parser import load_dpomdp

    return upper_bound(load_dpomdp(path), math.inf, INF_DISCOUNT).value


def benchmark_table() -> pd.DataFrame:
    """Every bundled instance with agents, |S|, |A_i|, |Ω_i|, discount, optima (γ =
    1) and the upper bound at γ = 0.9, h = inf."""
    published: dict[str, dict[int, float]] = defaultdict(dict)
    for (instance, horizon, discount), known in optima().items():
        if discount == 1.0:
            published[instance][horizon] = known.value
    paths = instances()
    bounds = cached_bounds(paths, INF_DISCOUNT, inf_bound)
    rows = []
    for name, path in paths.items():
        header = read_header(path)
        rows.append(
            {
                "instance": name,
                "agents": len(header.agent_names),
                "states": len(header.state_names),
                "actions": ",".join(str(len(a)) for a in header.action_names),
                "observations": ",".join(
                    str(len(o)) for o in header.observation_names
                ),
                "discount": header.discount,
                "published optima (γ = 1)": _optima_text(published[name]),
                # none is published at h = inf: how far a controller may be from best
                "upper bound (γ = 0.9, h = inf)": round(bounds[name], 6),
            }
        )
    return pd.DataFrame(rows)


def markdown(table: pd.DataFrame) -> str:
    """The table as GitHub markdown (no extra dependency)."""
    header = "| " + " | ".join(table.columns) + " |"
    rule = "|" + "|".join("---" for _ in table.columns) + "|"
    body = [
        "| "
        + " | ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in row)
        + " |"
        for row in table.itertuples(index=False)
    ]
    return "\n".join([header, rule, *body])
