"""MkDocs hook: MathJax's script published with the site, so math renders offline.

pymdownx.arithmatex marks the math (``$...$``, ``$$...$$``) in ``arithmatex``
elements; MathJax 3 (``tex-svg.js``: TeX in, SVG out, one file with no fonts to
fetch) typesets them. The script comes from the django-static-mathjax package of the
docs extra (it ships MathJax's files and needs no Django to read them); this hook
adds it to the site, at the path mkdocs.yml's extra_javascript names.
"""

from __future__ import annotations

from pathlib import Path

import mathjax
from mkdocs.structure.files import File, Files

SCRIPT = "javascripts/mathjax/tex-svg.js"


def script_source() -> Path:
    """The installed MathJax's single-file TeX-to-SVG component."""
    return Path(mathjax.__file__).parent / "static" / "mathjax" / "es5" / "tex-svg.js"


def on_files(files: Files, config) -> Files:
    files.append(File.generated(config, SCRIPT, abs_src_path=str(script_source())))
    return files
