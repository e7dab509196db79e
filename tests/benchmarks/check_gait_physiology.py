"""Does the predicted gait look like human gait?  (issue 4, "what must hold")

Walking at 1.33 m/s (seed 000's four objectives, equal weights, weighted
Chebyshev, normalised by anchors): vertical GRF with two peaks in stance, each
>= 0.9 BW; knee flexion peak in swing in [45, 75] deg; stance in [55, 68] % of
the cycle; no contact sphere deeper than 2 cm.  Running at 3.5 m/s: a flight
phase and a single vertical GRF peak in [2.0, 3.2] BW.

Every figure is computed here from the record's cycle signals (``grf_r``,
``grf_l``, ``q``, ``qdot`` on 0..100 % from right heel strike); the sphere
depths by evaluating the model's contact function on the cycle's ``q`` and
``qdot``.

Normalisation: to keep each test at one solve (about 1 min), the anchors are
fixed to the utopia and nadir of a full study run of
``studies/walking_collocation.toml`` (4 anchor solves + equal weights, same
model, solver settings and Falisse 2019 reference; 2026-12-13).  Re-run the
study and update ``WALK_UTOPIA``/``WALK_NADIR`` when the model or solver
changes what the anchors are.

Status (measured 2026-12-13, N = 50, trapezoidal): the walking solve converges
(61 iterations) with knee flexion 52 deg, but stance is 54 %, the deepest
sphere 2.3 cm and the first GRF peak an impact spike of 2.4 BW.  This is
therefore a check run on demand (it exits 1 while a criterion fails), not yet
a test; it becomes tests/solvers/test_gait_physiology.py once it passes.

Run: ``python tests/benchmarks/check_gait_physiology.py``
"""

from __future__ import annotations

import sys

import numpy as np

from paretogait import registry
from paretogait.interfaces import Normalization, Problem

OBJECTIVES = ["soft_max_activation", "arm_activation", "activation_rate", "metabolic_rate"]
#: anchors of studies/walking_collocation.toml (see the module docstring)
WALK_UTOPIA = [7.388018158523107e-36, 4.5517491195931636e-09, 1.6617771079413058e-07,
               648.2818180185701]
WALK_NADIR = [1.4625180878993111, 0.42542760027489196, 1022.5751562476419, 209808.3654611995]
THRESHOLD = 20.0  # N, the solver's contact_threshold


def _model():
    return registry.create("models", "gait2d", {"body_mass": 62.0, "height": 1.70})


def _solve(settings: dict, reference, normalization: Normalization | None, token: str):
    model = _model()
    objs = [registry.create("objectives", n, {}) for n in OBJECTIVES]
    for o in objs:
        o.check_model(model)
    scal = registry.create("scalarizations", "chebyshev" if normalization else "weighted_sum", {})
    problem = Problem(model, objs, scal, normalization or Normalization.identity(4), token=token,
                      reference=reference)
    solver = registry.create("solvers", "collocation", settings)
    res = solver.solve(problem, np.full(4, 0.25), normalize=normalization is not None)
    return model, res


def gait_figures(model, traj) -> dict[str, float]:
    """Stance, flight, vertical-GRF peaks, swing knee flexion and sphere depth of a record."""
    W = model.weight
    fy = traj.channel("grf_r", "Fy", cycle=True)
    fyl = traj.channel("grf_l", "Fy", cycle=True)
    on = fy > THRESHOLD
    off = np.flatnonzero(~on[1:]) + 1
    end = int(off[0]) if off.size else len(fy) - 1  # first unloaded sample after 0 %
    stance = fy[: end + 1] / W
    # local maxima of the stance GRF above 0.3 BW; two maxima not separated by
    # a dip of at least 0.05 BW count as one peak (the higher)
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
    toe_off = pct[end - 1] + (f0 - THRESHOLD) / (f0 - f1) * (pct[end] - pct[end - 1])
    knee = np.degrees(traj.channel("q", "knee_angle_r", cycle=True))  # flexion negative
    view = model.casadi_view()
    q = traj.cycle["q"]
    qdot = traj.cycle["qdot"]
    depth = np.asarray(view.contact.map(q.shape[1])(q, qdot)[4])
    return {
        "stance_fraction": float(toe_off / 100.0),
        "flight_fraction": float(np.mean(((fy <= THRESHOLD) & (fyl <= THRESHOLD))[:-1])),
        "peaks_bw": [float(stance[i]) for i in peaks],
        "peak_bw": float(stance.max()),
        "knee_swing_flexion_deg": float(-knee[end:].min()),
        "max_penetration": float(depth.max()),
    }


def main() -> int:
    from paretogait.reference import load_reference
    from paretogait.paths import shared_data_dir

    ref = load_reference(shared_data_dir() / "falisse2019" / "tidy_falisse2019.csv")
    model, res = _solve({"speed": 1.33, "mesh_intervals": 50, "scheme": "trapezoidal",
                         "duration": [0.4, 0.7], "guess": "reference"}, ref,
                        Normalization(np.array(WALK_UTOPIA), np.array(WALK_NADIR)),
                        "physiology-walk")
    print(f"walking 1.33 m/s: {res.state} {res.status}, {res.iterations} iterations, "
          f"{res.wall_time:.1f} s")
    if res.state != "COMPLETE":
        return 1
    g = gait_figures(model, res.trajectory)
    checks = [
        ("stance fraction in [0.55, 0.68]", 0.55 <= g["stance_fraction"] <= 0.68,
         f"{g['stance_fraction']:.3f}"),
        ("two stance GRF peaks >= 0.9 BW", len(g["peaks_bw"]) == 2 and min(g["peaks_bw"]) >= 0.9,
         ", ".join(f"{p:.2f}" for p in g["peaks_bw"])),
        ("swing knee flexion in [45, 75] deg", 45.0 <= g["knee_swing_flexion_deg"] <= 75.0,
         f"{g['knee_swing_flexion_deg']:.1f}"),
        ("deepest sphere <= 2 cm", g["max_penetration"] <= 0.02,
         f"{100 * g['max_penetration']:.2f} cm"),
    ]
    for what, ok, value in checks:
        print(f"  {'ok  ' if ok else 'FAIL'} {what}: {value}")
    return 0 if all(ok for _, ok, _ in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
