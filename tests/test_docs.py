"""The documentation: the site builds in strict mode, the README stays short, and
every block a script regenerates is where its script writes it.

The strict build fails on a broken link (to a page, an anchor or a repository file),
a page missing from the nav, or a docstring the API pages cannot read; it takes a
few seconds, so it runs with the fast tests.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from pso_decpomdp.report.markers import BLOCKS

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built once in strict mode for the tests that read it."""
    from mkdocs.commands.build import build
    from mkdocs.config import load_config

    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("NO_MKDOCS_2_WARNING", "1")
        site = tmp_path_factory.mktemp("docs") / "site"
        build(load_config(str(ROOT / "mkdocs.yml"), strict=True, site_dir=str(site)))
    return site


def test_the_site_builds_in_strict_mode(site):
    # The API pages hold the contracts' docstrings, not just their headings.
    problems = (site / "api" / "problems.html").read_text(encoding="utf-8")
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


def load_hook(name: str):
    import importlib.util

    path = ROOT / "docs" / "hooks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_page_missing_from_the_nav_is_listed_under_more(tmp_path):
    from types import SimpleNamespace

    hook = load_hook("unlisted_pages")
    (tmp_path / "api").mkdir()
    for page in ("index.md", "new.md", "api/index.md"):
        (tmp_path / page).write_text("# x\n")
    config = SimpleNamespace(docs_dir=str(tmp_path),
                             nav=[{"Home": "index.md"}, {"API": ["api/index.md"]}])
    assert hook.on_config(config).nav[-1] == {"More": ["new.md"]}
    assert len(hook.on_config(config).nav) == 3  # nothing left to list: unchanged


def test_links_to_repository_files_point_into_the_published_copy():
    hook = load_hook("repo_files")
    assert hook._site_uri("paper.md", "../reports/paper/README.md") == (
        "repo/reports/paper/README.md")
    assert hook._site_uri("problems/fsc.md", "../usage.md") == "usage.md"
    assert hook._site_uri("repo/reports/paper/README.md", "tiger_sweep.png") == (
        "repo/reports/paper/tiger_sweep.png")
    # Unknown or external targets stay as written, for the strict build to judge.
    assert hook._site_uri("paper.md", "../no/such/file.png") is None
    assert hook._site_uri("paper.md", "https://example.org/x.png") is None
    assert hook._site_uri("paper.md", "../../outside.md") is None


def test_the_built_pages_render_math_offline_and_link_the_design_sections(site):
    page = (site / "leaderboard.html").read_text(encoding="utf-8")
    assert page.count('class="arithmatex"') >= 10  # 10^4, |S|^2 JO (...), ...
    assert r"\(10^4\)" in page
    assert '<script src="javascripts/mathjax/tex-svg.js"' in page
    script = site / "javascripts" / "mathjax" / "tex-svg.js"
    assert script.stat().st_size > 1_000_000
    assert b"MathJax" in script.read_bytes()
    design = (site / "design.html").read_text(encoding="utf-8")
    assert '<a href="design.html#1-the-model">§1</a>' in design
    # "." separates words in the search index, "=" does not: horizon=inf is a word.
    index = json.loads((site / "search" / "search_index.json").read_text())
    separator = re.compile(index["config"]["separator"])
    assert "horizon=inf" in separator.split("problem.horizon=inf")
    assert any("horizon=inf" in doc["text"] for doc in index["docs"])


def _table_options(page: str, row: str) -> set[str]:
    """The backticked options in the second column of a page's table row ``row``."""
    text = (ROOT / "docs" / page).read_text(encoding="utf-8")
    line = next(ln for ln in text.splitlines() if ln.startswith(f"| `{row}` |"))
    return set(re.findall(r"`([^`]+)`", line.split("|")[2]))


@pytest.mark.parametrize("group", ["problem", "policy", "optimizer"])
def test_the_usage_table_lists_every_registered_option(group):
    from pso_decpomdp import registry

    assert _table_options("usage.md", f"{group}=") == set(registry.options(group))


def test_the_design_names_every_registered_searcher():
    from pso_decpomdp import registry

    text = (ROOT / "docs" / "design.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`optimizer=(\w+)`", text))
    assert named == set(registry.options("optimizer"))


def test_the_searchers_page_has_a_row_per_registered_searcher():
    from pso_decpomdp import registry

    text = (ROOT / "docs" / "searchers.md").read_text(encoding="utf-8")
    rows = set(re.findall(r"^\| `(\w+)` \|", text, re.MULTILINE))
    assert rows == set(registry.options("optimizer"))


def test_the_layout_names_every_module():
    """docs/layout.md names every module of the package (by file name)."""
    text = (ROOT / "docs" / "layout.md").read_text(encoding="utf-8")
    package = ROOT / "pso_decpomdp"
    modules = {p.name for p in package.rglob("*.py")
               if p.name != "__init__.py" and "conf" not in p.parts}
    missing = sorted(m for m in modules if m not in text and m[:-3] not in text)
    assert not missing


def test_a_design_citation_becomes_a_link_outside_code_and_links():
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "section_links", ROOT / "docs" / "hooks" / "section_links.py")
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    html = ("<p>seeded (docs/design.md §8), <code>docs/design.md §8</code>, "
            '<a href="x">design.md §8</a>, design.md §99, §8</p>')
    assert hook.link(html, "api/runner.html", on_design_page=False) == (
        '<p>seeded (<a href="../design.html#8-budget-and-seeding">docs/design.md '
        '§8</a>), <code>docs/design.md §8</code>, <a href="x">design.md §8</a>, '
        "design.md §99, §8</p>")
