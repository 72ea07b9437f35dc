"""The code style is enforced, not only declared: ruff (88 columns) finds nothing."""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    ruff = Path(sys.executable).parent / "ruff"
    done = subprocess.run([str(ruff), "check", "pso_decpomdp", "scripts", "tests"],
                          cwd=REPO, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stdout[-2000:]


def test_comments_cite_sections_of_the_design_document_that_exist():
    """Comments cite docs/design.md §n, never a document outside the repository."""
    import re

    design = (REPO / "docs" / "design.md").read_text()
    sections = set(re.findall(r"^## (\d+)\.", design, re.MULTILINE))
    cited, outside = set(), []
    for top in ("pso_decpomdp", "conf", "scripts", "tests"):
        for path in (REPO / top).rglob("*"):
            if path.suffix not in (".py", ".yaml") or path.name == "test_lint.py":
                continue
            text = path.read_text()
            cited |= set(re.findall(r"docs/design\.md §(\d+)", text))
            cited |= set(re.findall(r"docs/design\.md §\d+(?:, | and )§(\d+)", text))
            if re.search(r"SPEC (§|section)", text):
                outside.append(str(path.relative_to(REPO)))
    assert not outside
    assert cited and cited <= sections, cited - sections
