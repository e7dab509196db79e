"""Weighted Chebyshev scalarisation (seed 000, equation 2), in epigraph form.

``min max_i w_i * Jn_i`` is written as ``min t  s.t.  w_i * Jn_i - t <= 0``,
which keeps the NLP smooth.  Unlike a weighted sum, it reaches solutions in
non-convex parts of the Pareto front (Miettinen 1999, Nonlinear
Multiobjective Optimization, section 3.4).
"""

from __future__ import annotations

from typing import Any

from paretogait.interfaces import Scalarization


class WeightedChebyshev(Scalarization):
    """``min t`` subject to ``w_i * Jn_i <= t`` for every objective ``i``."""

    uses_epigraph = True

    def __init__(self) -> None:
        pass

    def _formulate(self, Jn: list[Any], w: list[Any], t: Any) -> tuple[Any, list[Any]]:
        return t, [wi * ji - t for wi, ji in zip(w, Jn)]
