"""Generated text between two HTML-comment markers of a README, replaced in place."""

from __future__ import annotations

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
