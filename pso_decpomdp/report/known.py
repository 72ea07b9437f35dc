"""What the report knows about each problem's fitness scale: one table per problem.

Tiger (docs/design.md §4): the optimum 144 (8 x expected return 18), plateaus 22 apart,
and the paper's suboptimal plateaus 122 and 100. Navigation (docs/design.md §6): the
Euclidean start distance 7.3, the most a trial can gain. Figures, summary tables and
the paper report read these values from here only.
"""

from __future__ import annotations

from dataclasses import dataclass

from pso_decpomdp.problems.tiger import PaperTiger


@dataclass(frozen=True)
class KnownValues:
    """Known values of one problem's fitness.

    Attributes:
        optimum: the best fitness (a line on curves, always a histogram bar).
        step: spacing of a discrete fitness's plateaus.
        plateaus: the paper's suboptimal plateaus, best first.
        start_distance: the Euclidean distance of the agents' starts.
    """

    optimum: float | None = None
    step: float | None = None
    plateaus: tuple[float, ...] = ()
    start_distance: float | None = None

    @property
    def good(self) -> float:
        """The lowest plateau worth counting: trials at or above it did well."""
        return min(self.plateaus)


KNOWN: dict[str, KnownValues] = {
    "tiger": KnownValues(
        optimum=PaperTiger.known_optimum, step=22.0, plateaus=(122.0, 100.0)
    ),
    "navigation": KnownValues(start_distance=7.3),
}


def known(problem: str) -> KnownValues:
    """The known values of ``problem`` (empty for a problem without any)."""
    return KNOWN.get(problem, KnownValues())
