"""One row per bundled benchmark: sizes, the file's discount and the published optima.

Printed by ``decpomdp-pso-report benchmarks``.
"""

from __future__ import annotations

from collections import defaultdict

import pandas as pd

from pso_decpomdp.benchmarks import instances, optima
from pso_decpomdp.dpomdp.parser import read_header

# Optima up to this horizon are listed one by one; longer ones are summarized.
LISTED_HORIZONS = 10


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
    """Every bundled instance with agents, |S|, |A_i|, |Ω_i|, discount and optima (γ =
    1)."""
    published: dict[str, dict[int, float]] = defaultdict(dict)
    for (instance, horizon, discount), known in optima().items():
        if discount == 1.0:
            published[instance][horizon] = known.value
    rows = []
    for name, path in instances().items():
        header = read_header(path)  # the sizes only: no T, O or R is parsed
        rows.append(
            {
                "instance": name,
                "agents": len(header.agent_names),
                "states": len(header.state_names),
                "actions": ",".join(str(len(a)) for a in header.action_names),
                "observations": ",".join(
                    str(len(o)) for o in header.observation_names),
                "discount": header.discount,
                "published optima (γ = 1)": _optima_text(published[name]),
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
