"""Does a predicted gait look like human gait?  (issue 4, "what must hold")

Figures of a collocation record's full cycle (``grf_r``, ``grf_l``, ``q``,
``qdot`` on 0..100 % from right heel strike) and the criteria of the issue:

* walking: vertical GRF with two peaks in stance, each >= 0.9 BW; knee
  flexion peak in swing in [45, 75] deg; stance in [55, 68] % of the cycle;
  no contact sphere deeper than 2 cm;
* running: a flight phase and a single vertical GRF peak in [2.0, 3.2] BW.

Used by ``tests/solvers/test_gait_physiology.py`` and the on-demand script
``tests/benchmarks/check_gait_physiology.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["gait_figures", "running_checks", "walking_checks"]


def gait_figures(model: Any, traj: Any, threshold: float = 20.0) -> dict[str, Any]:
    """Stance, flight, vertical-GRF peaks, swing knee flexion and sphere depth.

    ``threshold`` (N) is the vertical force above which a foot is in contact
    (the solver's ``contact_threshold``).  GRF peaks are the local maxima of
    the right foot's stance vertical GRF above 0.3 BW; two maxima not
    separated by a dip of at least 0.05 BW count as one (the higher).  Sphere
    depths come from the model's contact function on the cycle's ``q`` and
    ``qdot``.
    """
    W = model.weight
    lay = model.layout()
    vertical = lay.contact_channels[1]
    fy = traj.channel(lay.sides[0].contact, vertical, cycle=True)
    fyl = traj.channel(lay.sides[1].contact, vertical, cycle=True)
    on = fy > threshold
    off = np.flatnonzero(~on[1:]) + 1
    end = int(off[0]) if off.size else len(fy) - 1  # first unloaded sample after 0 %
    stance = fy[: end + 1] / W
    peaks: list[int] = []
    for i in range(1, end):
        if stance[i] > stance[i - 1] and stance[i] >= stance[i + 1] and stance[i] > 0.3:
            if peaks and stance[peaks[-1] : i + 1].min() > min(stance[peaks[-1]], stance[i]) - 0.05:
                peaks[-1] = i if stance[i] > stance[peaks[-1]] else peaks[-1]
            else:
                peaks.append(i)
    # toe-off between samples end-1 and end, by linear interpolation
    pct = traj.percent
    f0, f1 = fy[end - 1], fy[end]
    toe_off = pct[end - 1] + (f0 - threshold) / (f0 - f1) * (pct[end] - pct[end - 1])
    knee = np.degrees(traj.channel("q", lay.side_coordinate(0, "knee"), cycle=True))  # flexion negative
    q, qdot = traj.cycle["q"], traj.cycle["qdot"]
    depth = np.asarray(model.casadi_view().functions["contact"].map(q.shape[1])(q=q, qdot=qdot)["depth"])
    return {
        "stance_fraction": float(toe_off / 100.0),
        "flight_fraction": float(np.mean(((fy <= threshold) & (fyl <= threshold))[:-1])),
        "peaks_bw": [float(stance[i]) for i in peaks],
        "peak_percent": [float(pct[i]) for i in peaks],
        "peak_bw": float(stance.max()),
        "knee_swing_flexion_deg": float(-knee[end:].min()),
        "max_penetration": float(depth.max()),
    }


def walking_checks(g: dict[str, Any]) -> list[tuple[str, bool, str]]:
    """``(criterion, holds, value)`` for the walking criteria of issue 4."""
    return [
        ("stance fraction in [0.55, 0.68]", 0.55 <= g["stance_fraction"] <= 0.68,
         f"{g['stance_fraction']:.3f}"),
        ("two stance GRF peaks >= 0.9 BW", len(g["peaks_bw"]) == 2 and min(g["peaks_bw"]) >= 0.9,
         ", ".join(f"{p:.2f}" for p in g["peaks_bw"])),
        ("swing knee flexion in [45, 75] deg", 45.0 <= g["knee_swing_flexion_deg"] <= 75.0,
         f"{g['knee_swing_flexion_deg']:.1f}"),
        ("deepest sphere <= 2 cm", g["max_penetration"] <= 0.02,
         f"{100 * g['max_penetration']:.2f} cm"),
    ]


def running_checks(g: dict[str, Any]) -> list[tuple[str, bool, str]]:
    """``(criterion, holds, value)`` for the running criteria of issue 4."""
    return [
        ("flight phase", g["flight_fraction"] > 0.0, f"{g['flight_fraction']:.2f} of the cycle"),
        ("single stance GRF peak in [2.0, 3.2] BW",
         len(g["peaks_bw"]) == 1 and 2.0 <= g["peaks_bw"][0] <= 3.2,
         ", ".join(f"{p:.2f}" for p in g["peaks_bw"])),
    ]
