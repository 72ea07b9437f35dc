"""MkDocs hook: every "design.md §n" in the site is a link to that section.

The code and the pages cite the design document's sections as ``docs/design.md §n``
(and design.md itself as ``§n``); in the built site each citation outside code and
links becomes a link to the section's anchor, on the Markdown pages and on the API
pages generated from the docstrings alike.
"""

from __future__ import annotations

import re
from pathlib import Path

from markdown.extensions.toc import slugify
from mkdocs.utils import get_relative_url

DESIGN = Path(__file__).resolve().parents[1] / "design.md"
HEADING = re.compile(r"^## (\d+)\. (.+)$", re.MULTILINE)
# Code, preformatted text and links are left alone.
SKIP = re.compile(r"(<(pre|code|a)\b.*?</\2>)", re.DOTALL)
CITATION = re.compile(r"(?:docs/)?design\.md §(\d+)")
# On design.md itself "§n" alone cites a section too.
OWN = re.compile(r"(?:(?:docs/)?design\.md )?(?<![\w/;])§(\d+)")


def anchors() -> dict[str, str]:
    """Section number -> its heading's anchor in design.html."""
    text = DESIGN.read_text(encoding="utf-8")
    return {n: slugify(f"{n}. {title}", "-") for n, title in HEADING.findall(text)}


def link(html: str, page_url: str, on_design_page: bool) -> str:
    """``html`` with each citation of a known section as a link."""
    known = anchors()
    target = get_relative_url("design.html", page_url)

    def cite(match: re.Match) -> str:
        number = match.group(1)
        if number not in known:
            return match.group(0)
        return f'<a href="{target}#{known[number]}">{match.group(0)}</a>'

    parts = SKIP.split(html)
    out = []
    # re.split with two groups: text, whole skipped element, tag name, text, ...
    for i in range(0, len(parts), 3):
        out.append((OWN if on_design_page else CITATION).sub(cite, parts[i]))
        if i + 1 < len(parts):
            out.append(parts[i + 1])
    return "".join(out)


def on_page_content(html: str, page, config, files) -> str:
    return link(html, page.url, page.file.src_uri == "design.md")
