"""Augmented weighted Chebyshev scalarisation.

``min t + rho * sum_i Jn_i  s.t.  w_i * Jn_i <= t``.  The small augmentation
term rules out weakly Pareto-optimal solutions that plain Chebyshev can
return (Steuer & Choo 1983; Miettinen 1999, section 3.4.5).
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import Field

from paretogait.interfaces import Scalarization


class AugmentedChebyshev(Scalarization):
    """Weighted Chebyshev plus ``rho`` times the sum of the normalised objectives."""

    uses_epigraph = True

    def __init__(self, *, rho: Annotated[float, Field(ge=0)] = 1.0e-3) -> None:
        self.rho = rho

    def _formulate(self, Jn: list[Any], w: list[Any], t: Any) -> tuple[Any, list[Any]]:
        total = Jn[0]
        for j in Jn[1:]:
            total = total + j
        return t + self.rho * total, [wi * ji - t for wi, ji in zip(w, Jn)]
