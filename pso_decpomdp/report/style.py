"""One look for every figure: Agg backend, colours, fonts, and how files are saved.

Sizes are chosen for the README, which shows a figure about 700 px wide: a 7-inch
figure saved at 150 dpi is 1050 px, so 11 pt text still reads at about 15 px.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, never a window; must precede pyplot

import matplotlib.pyplot as plt

from pso_decpomdp import registry

DPI = 150
WIDTH = 7.0  # inches
FORMATS = ("png", "pdf")

# Okabe-Ito colour-blind safe palette: PSO blue, random search vermillion, then the
# rest for further optimizers or sweep variants.
OPTIMIZER_COLOURS = {"pso": "#0072B2", "random": "#D55E00"}
# Okabe-Ito, then four of Tol's muted colours: distinct for up to 12 labels.
EXTRA_COLOURS = ("#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
                 "#882255", "#999999", "#44AA99", "#AA4499")
AGENT_COLOURS = ("#E69F00", "#0072B2", "#009E73", "#CC79A7", "#D55E00", "#56B4E9")
OBSTACLE_COLOUR = "#333333"


RC = {
    "font.size": 11,
    "axes.titlesize": 12,
    "axes.labelsize": 11,
    "legend.fontsize": 10,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.05,
    "pdf.fonttype": 42,  # embed TrueType: text stays text in the PDF
}


def display_name(label: str) -> str:
    """'pso' -> 'PSO', 'pso w=0.7' -> 'PSO w=0.7' (the searchers' declared
    ``display_name``, pso_decpomdp/registry.py); unknown names pass through."""
    return registry.display_name("optimizer", label)


def problem_name(problem: str) -> str:
    """'tiger' -> 'Tiger' (the problem's declared ``display_name``); unknown names
    pass through."""
    return registry.display_name("problem", str(problem))


def colours_for(labels: list[str]) -> dict[str, str]:
    """A colour per label: PSO and random search fixed, others from a palette.

    Variants of one optimizer (``pso w=0.4``, ``pso w=0.7``) get distinct colours; a
    bare optimizer name always gets its own colour.
    """
    colours, spare = {}, iter(EXTRA_COLOURS * 4)
    taken = set()
    for label in labels:
        colour = OPTIMIZER_COLOURS.get(str(label))
        if colour is None or colour in taken:
            colour = next(spare)
        colours[label] = colour
        taken.add(colour)
    return colours


def order_labels(labels) -> list[str]:
    """PSO first, random search second, then the rest in order of appearance."""
    labels = list(dict.fromkeys(labels))
    rank = {"pso": 0, "random": 1}
    return sorted(labels, key=lambda s: (rank.get(str(s).split(" ")[0], 2),))


def save(fig: plt.Figure, out_dir: Path, stem: str) -> list[Path]:
    """Save ``fig`` as <out_dir>/<stem>.png (at DPI) and .pdf; close it; the paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in FORMATS:
        path = out_dir / f"{stem}.{fmt}"
        # Fixed metadata: the same results give byte-identical PDFs.
        metadata = {"CreationDate": None} if fmt == "pdf" else {"Software": None}
        fig.savefig(path, dpi=DPI, metadata=metadata)
        paths.append(path)
    plt.close(fig)
    return paths
