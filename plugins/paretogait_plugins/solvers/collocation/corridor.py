"""A prediction held inside an experimental corridor: what walking like the reference costs (issue 12).

:func:`corridor_bounds` turns reference curves (mean +- k SD, on the
reference's percent grid) into per-node bounds of the model's coordinates;
:func:`solve_in_corridor` solves the collocation problem with those bounds
intersected with the transcription's own, then restores them.  Node ``k`` of
the half cycle is at ``k/N x 50 %`` of the cycle for the first side and
``50 %`` later for its mirror image, as the reference initial guess places
them (:mod:`.guess`).  Model-agnostic: the mapping from reference quantities
to coordinates is the model's ``reference_maps()`` and its mirror.

Reading a corridor solve against the free one (same weights and anchors):
if it is infeasible the model cannot walk like the reference at these
settings; if every normalised objective is higher inside the corridor, no
weighting of those objectives selects the reference pattern
(``tests/benchmarks/corridor_diagnostic.py``, docs/physiology.md, "The sole").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from paretogait.errors import InputError

__all__ = ["corridor_bounds", "corridor_box", "solve_in_corridor"]


def corridor_bounds(model: Any, reference: Any, quantities: list[str], N: int,
                    k_sd: float = 1.0, window: tuple[float, float] | None = None,
                    ) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Coordinate index -> (lower, upper) at nodes ``0..N`` (model units): the reference mean +- ``k_sd`` SD.

    ``window``: ``(start, end)`` in percent of the gait cycle of each side (from its
    heel strike); a node of a side outside it is left free (bounds -inf, +inf), so a
    corridor can hold one phase only, e.g. ``(60, 80)`` the swing of running.
    """
    if not k_sd > 0:
        raise InputError(f"corridor: the half-width must be > 0 SD; got {k_sd!r}")
    if window is not None and not 0.0 <= window[0] < window[1] <= 100.0:
        raise InputError(f"corridor: the window must be 0 <= start < end <= 100 (% of the cycle); got {window!r}")
    lay = model.layout()
    names = lay.coordinate_names
    perm, sign = model.mirror.perm_sign("q")
    half = np.linspace(0.0, 50.0, N + 1)
    maps = model.reference_maps()
    out: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for quantity in quantities:
        ref_map = maps.get(quantity)
        if ref_map is None or ref_map.signal != "q":
            raise InputError(f"corridor: the model maps no coordinate to reference quantity {quantity!r}")
        curve = reference.get(quantity)
        if curve.sd is None:
            raise InputError(f"corridor: reference quantity {quantity!r} has no SD")
        i = names.index(ref_map.channel)
        j = int(perm[i])
        for idx, phase, s in ((i, half, 1.0), (j, half + 50.0, float(sign[j]))):
            c = curve.resample(phase)
            m, sd = np.asarray(c.mean, dtype=float), np.asarray(c.sd, dtype=float)
            a = s * ((m - k_sd * sd) * ref_map.scale + ref_map.offset)
            b = s * ((m + k_sd * sd) * ref_map.scale + ref_map.offset)
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            if window is not None:
                outside = (phase < window[0]) | (phase > window[1])
                lo, hi = np.where(outside, -np.inf, lo), np.where(outside, np.inf, hi)
            out[idx] = (lo, hi)
            if j == i:
                break
    return out


def corridor_box(tr: Any, bounds: dict[int, tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """The transcription's variable bounds ``(lbx, ubx)`` (copies) intersected with the corridor ``bounds``."""
    lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
    start = tr.index["X"].start
    for i, (lo, hi) in bounds.items():
        cols = start + np.arange(tr.N + 1) * tr.nx + i
        lbx[cols] = np.maximum(np.asarray(lo) / tr.x_scale[i], lbx[cols])
        ubx[cols] = np.minimum(np.asarray(hi) / tr.x_scale[i], ubx[cols])
    return lbx, ubx


def solve_in_corridor(solver: Any, problem: Any, w: Any, bounds: dict[int, tuple[np.ndarray, np.ndarray]],
                      **solve_options: Any) -> Any:
    """``solver.solve(problem, w, ...)`` with the coordinates of ``bounds`` held inside them at every node."""
    from .cache import compiled_entry_ready

    entry = solver._cached(problem)  # the transcription the solve uses
    if compiled_entry_ready(entry["tr"]):
        entry.update(solver._build(problem))
    tr = entry["tr"]
    lbx0, ubx0 = tr.lbx.copy(), tr.ubx.copy()
    try:
        tr.lbx[:], tr.ubx[:] = corridor_box(tr, bounds)
        return solver.solve(problem, w, **solve_options)
    finally:
        tr.lbx[:], tr.ubx[:] = lbx0, ubx0
