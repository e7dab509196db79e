"""Weighted-sum scalarisation ``sum_i w_i * Jn_i``.

Finds only the convex hull of the Pareto front (Das & Dennis 1997); kept as
the classic baseline, e.g. Falisse et al. 2019 equation 2.1.
"""

from __future__ import annotations

from typing import Any

from paretogait.interfaces import Scalarization


class WeightedSum(Scalarization):
    """``sum_i w_i * Jn_i``, no constraints."""

    uses_epigraph = False

    def __init__(self) -> None:
        pass

    def _formulate(self, Jn: list[Any], w: list[Any], t: Any) -> tuple[Any, list[Any]]:
        total = w[0] * Jn[0]
        for wi, ji in zip(w[1:], Jn[1:]):
            total = total + wi * ji
        return total, []
