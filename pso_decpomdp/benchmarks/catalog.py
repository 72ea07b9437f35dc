"""One row per bundled benchmark: sizes, the file's discount, the published optima and
the model's upper bound at gamma = 0.9, h = inf (dpomdp/bounds.py).

Printed by ``decpomdp-pso-report benchmarks``.
"""

from __future__ import annotations

import math
from collections import defaultdict

import pandas as pd

from pso_decpomdp.benchmarks import instances, optima
from pso_decpomdp.dpomdp.bounds import upper_bound
from pso_decpomdp.dpomdp.parser import load_dpomdp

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


def benchmark_table() -> pd.DataFrame:
    """Every bundled instance with agents, |S|, |A_i|, |Ω_i|, discount, optima (γ =
    1) and the upper bound at γ = 0.9, h = inf."""
    published: dict[str, dict[int, float]] = defaultdict(dict)
    for (instance, horizon, discount), known in optima().items():
        if discount == 1.0:
            published[instance][horizon] = known.value
    rows = []
    for name, path in instances().items():
        model = load_dpomdp(path)
        rows.append(
            {
                "instance": name,
                "agents": model.n_agents,
                "states": model.n_states,
                "actions": ",".join(map(str, model.n_actions)),
                "observations": ",".join(map(str, model.n_observations)),
                "discount": model.discount,
                "published optima (γ = 1)": _optima_text(published[name]),
                # none is published at h = inf: how far a controller may be from best
                "upper bound (γ = 0.9, h = inf)": round(
                    upper_bound(model, math.inf, INF_DISCOUNT).value, 6
                ),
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
