"""The option lists of ``decpomdp-pso --help``, read from the registry.

conf/hydra/help/decpomdp.yaml is the help screen (Hydra's help template); its
``${decpomdp_options:}`` is this module's text: every problem, policy and searcher
with the first comment line of its YAML, so a new option is listed without an edit.
"""

from __future__ import annotations

from pso_decpomdp import registry

_TITLES = {
    "problem": "Problems",
    "policy": "Policies, what is searched",
    "optimizer": "Searchers and planners",
}


def options_text() -> str:
    """One block per group: ``  name  summary`` lines under ``Title (group=NAME):``."""
    blocks = []
    for group in registry.GROUPS:
        found = registry.entries(group)
        width = max(len(name) for name in found)
        lines = [f"{_TITLES[group]} ({group}=NAME):"]
        lines += [f"  {name:<{width}}  {e.summary}" for name, e in found.items()]
        blocks.append("\n".join(lines))
    # Hydra fills the template with string.Template: a literal $ is written $$.
    return "\n\n".join(blocks).replace("$", "$$")
