"""MkDocs hook: a page under docs/ that the nav of mkdocs.yml does not list yet is
listed at the end, under "More", rather than left unreachable.

Pages land from several branches; each should get its place in the nav, but until it
does, the site still shows it (and its links are still checked by the strict build).
"""

from __future__ import annotations

from pathlib import Path

SECTION = "More"


def _listed(items) -> set[str]:
    """Every page path the nav names, at any depth."""
    found: set[str] = set()
    for item in items or []:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        if isinstance(value, list):
            found |= _listed(value)
        elif isinstance(value, str):
            found.add(value)
    return found


def on_config(config):
    docs = Path(config.docs_dir)
    pages = sorted(
        p.relative_to(docs).as_posix() for p in docs.rglob("*.md")
        if "hooks" not in p.relative_to(docs).parts
    )
    unlisted = [p for p in pages if p not in _listed(config.nav)]
    if unlisted and config.nav is not None:
        config.nav.append({SECTION: unlisted})
    return config
