"""Generated text between two HTML-comment markers of a page, replaced in place.

Every block a script regenerates is declared here once, with the page that holds it
(a path from the repository root): the full tables live on the documentation pages
under docs/, the README keeps only short headlines. A test checks that each page has
its block's markers.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


def replace_marked(path: Path, start: str, end: str, text: str) -> bool:
    """Put ``text`` between the ``start`` and ``end`` markers of ``path``.

    Returns False (and changes nothing) if the file or either marker is missing.
    """
    path = Path(path)
    if not path.is_file():
        return False
    content = path.read_text(encoding="utf-8")
    first, last = content.find(start), content.find(end)
    if first < 0 or last < first:
        return False
    path.write_text(content[: first + len(start)] + "\n" + text + "\n" + content[last:],
                    encoding="utf-8")
    return True


@dataclass(frozen=True)
class MarkedBlock:
    """A regenerated block: ``<!-- {name} start -->`` ... ``<!-- {name} end -->``."""

    page: str
    name: str

    @property
    def start(self) -> str:
        return f"<!-- {self.name} start -->"

    @property
    def end(self) -> str:
        return f"<!-- {self.name} end -->"

    def write(self, root: Path, text: str) -> bool:
        """Replace the block in ``root / page``; False (nothing written) if absent."""
        return replace_marked(Path(root) / self.page, self.start, self.end, text)


PAPER_NUMBERS = MarkedBlock("docs/paper.md", "make paper: numbers")
PAPER_HEADLINE = MarkedBlock("README.md", "make paper: headline")
LEADERBOARD_SUMMARY = MarkedBlock("docs/leaderboard.md", "make leaderboard: summary")
LEADERBOARD_HEADLINE = MarkedBlock("README.md", "make leaderboard: headline")
DPOMDP_SPEED = MarkedBlock("docs/performance.md", "make bench: dpomdp speed")
TARGETS_SPEED = MarkedBlock("docs/performance.md", "make bench: two targets")
BLOCKS = (PAPER_NUMBERS, PAPER_HEADLINE, LEADERBOARD_SUMMARY, LEADERBOARD_HEADLINE,
          DPOMDP_SPEED, TARGETS_SPEED)
