"""MkDocs hook: the repository files that the pages link to, published with the site.

A page under docs/ links a repository file the way GitHub resolves it, relative to
the page (``../reports/paper/tiger_fig1_histogram.png``), so the Markdown reads the
same on GitHub and in the site. MkDocs only publishes docs/: this hook adds every
such target that exists (and, for a linked Markdown file, what it links in turn)
under ``repo/`` in the site and points the links there. A link to a file that
exists nowhere is left as written, so ``mkdocs build --strict`` fails on it.
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path

from mkdocs.structure.files import File, Files, InclusionLevel

ROOT = Path(__file__).resolve().parents[2]
DOCS = "docs/"
PREFIX = "repo/"
# [text](target "title") and ![alt](target): the target, without its #anchor.
LINK = re.compile(r"(\]\()([^)\s#]+)([^)]*\))")
EXTERNAL = re.compile(r"^[a-z][a-z0-9+.-]*:|^/")


def _real(uri: str) -> str:
    """Repository path of a site file's source: docs/<uri>, or <path> for repo/."""
    return uri[len(PREFIX):] if uri.startswith(PREFIX) else DOCS + uri


def _site_uri(page_uri: str, target: str) -> str | None:
    """The site path of a link's target from the page ``page_uri``; None: unknown."""
    if EXTERNAL.match(target):
        return None
    here = posixpath.dirname(_real(page_uri))
    real = posixpath.normpath(posixpath.join(here, target))
    if real.startswith(DOCS):
        return real[len(DOCS):]
    if real.startswith("..") or not (ROOT / real).is_file():
        return None
    return PREFIX + real


def _links(text: str) -> list[str]:
    return [m.group(2) for m in LINK.finditer(text)]


def on_files(files: Files, config) -> Files:
    pending = [f for f in files if f.is_documentation_page()]
    while pending:
        page = pending.pop()
        text = Path(page.abs_src_path).read_text(encoding="utf-8")
        for target in _links(text):
            uri = _site_uri(page.src_uri, target)
            in_docs = uri is None or not uri.startswith(PREFIX)
            if in_docs or files.get_file_from_path(uri):
                continue
            # Published, but not a page of the nav: only docs/ pages must be in it.
            added = File.generated(config, uri, abs_src_path=str(ROOT / _real(uri)),
                                   inclusion=InclusionLevel.NOT_IN_NAV)
            files.append(added)
            if added.is_documentation_page():
                pending.append(added)
    return files


def on_page_markdown(markdown: str, page, config, files) -> str:
    here = posixpath.dirname(page.file.src_uri) or "."

    def point(match: re.Match) -> str:
        uri = _site_uri(page.file.src_uri, match.group(2))
        if uri is None:
            return match.group(0)
        return match.group(1) + posixpath.relpath(uri, here) + match.group(3)

    return LINK.sub(point, markdown)
