"""The documentation: the site builds in strict mode, the README stays short, and
every block a script regenerates is where its script writes it.

The strict build fails on a broken link (to a page, an anchor or a repository file),
a page missing from the nav, or a docstring the API pages cannot read; it takes a
few seconds, so it runs with the fast tests.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from pso_decpomdp.report.markers import BLOCKS

ROOT = Path(__file__).resolve().parents[1]


def test_the_site_builds_in_strict_mode(tmp_path, monkeypatch):
    from mkdocs.commands.build import build
    from mkdocs.config import load_config

    monkeypatch.setenv("NO_MKDOCS_2_WARNING", "1")
    site = tmp_path / "site"
    build(load_config(str(ROOT / "mkdocs.yml"), strict=True, site_dir=str(site)))
    # The API pages hold the contracts' docstrings, not just their headings.
    problems = (site / "api" / "problems" / "index.html").read_text(encoding="utf-8")
    assert "check_form" in problems
    # Repository files the pages link (figures, reports) are published beside them.
    assert (site / "repo" / "reports" / "paper" / "tiger_fig1_histogram.png").is_file()
    assert (site / "repo" / "reports" / "leaderboard" / "index.html").is_file()


def test_the_readme_is_short():
    assert len((ROOT / "README.md").read_text(encoding="utf-8").splitlines()) <= 250


def test_the_readme_links_exist():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    targets = re.findall(r"\]\(([^)#\s]+)", text)
    assert targets
    missing = [t for t in targets if "://" not in t and not (ROOT / t).exists()]
    assert not missing


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.name)
def test_each_regenerated_block_is_on_its_page(block):
    text = (ROOT / block.page).read_text(encoding="utf-8")
    assert text.count(block.start) == 1 and text.count(block.end) == 1
    assert text.index(block.start) < text.index(block.end)
