"""Non-dominated sets (minimisation), through pymoo's non-dominated sorting."""

from __future__ import annotations

import numpy as np

__all__ = ["non_dominated"]


def non_dominated(F: np.ndarray) -> np.ndarray:
    """Indices (sorted) of the rows of ``F`` that no other row dominates.

    Rows with a non-finite entry are never part of the front.  Duplicate rows
    are all kept.
    """
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or len(F) == 0:
        return np.zeros(0, dtype=int)
    finite = np.flatnonzero(np.all(np.isfinite(F), axis=1))
    if finite.size == 0:
        return np.zeros(0, dtype=int)
    if finite.size == 1:
        return finite
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    front = NonDominatedSorting().do(F[finite], only_non_dominated_front=True)
    return np.sort(finite[np.asarray(front, dtype=int)])
