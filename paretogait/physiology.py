"""Is a predicted gait human-like?  Figures and criteria of issue 12.

Model-agnostic: everything is read through the model contract (the layout's
sides, contact signals and the model's reference maps) from a trajectory's
full cycle (``trajectory.percent``, ``trajectory.cycle``: 0..100 % from the
first side's heel strike), so the same figures serve collocation and reflex
predictions.  Conventions are those of the reference data (OpenSim: knee
flexion negative, moments in N m/kg, GRF in BW).

``human_figures(model, trajectory, reference)`` returns a flat dict of
figures; ``walking_criteria`` / ``running_criteria`` turn it into
``(criterion, holds, value)`` triples that tests assert and
``tests/benchmarks/check_gait_physiology.py`` prints.

Definitions
-----------
* ``r2[q] = 1 - SS_res / SS_tot`` of the predicted curve against the
  experimental mean on the trajectory's percent grid; ``dev[q]`` is seed 000
  eq. 5's term (RMS error over RMS SD), ``dev_ja`` / ``dev_grf`` / ``dev_tq``
  the means over (hip, knee, ankle angle), (vertical, fore-aft GRF) and
  (hip, knee, ankle moment).
* Stance: the first side's vertical GRF above ``threshold`` (N) from 0 %;
  toe-off by linear interpolation.  GRF humps: local maxima of the stance
  vertical GRF above 0.3 BW, two maxima not separated by a dip of at least
  0.05 BW counting as one.  ``grf_max_bw``: the highest vertical GRF of the
  cycle (either side).
* ``traction_early``: the largest ratio |fore-aft| / vertical GRF of the first
  side in the first 15 % of the cycle where its vertical GRF is at least
  ``TRACTION_MIN_BW`` (0.1 BW; a ratio of small forces says nothing): the
  friction the landing uses.  Reported, not a criterion.  Human walking uses
  little: at most 0.17 in the Falisse 2019 reference, and a static friction of
  0.47 between shoe and floor prevents slips at heel strike over 1.0-1.9 m/s
  (Yamaguchi & Hokkirigawa 2008, Ind Health 46:23-31).
* Knee (degrees, flexion negative): ``knee_max_deg`` the most extended angle
  of the cycle; ``knee_loading_flexion_deg`` the flexion from heel strike to
  the most flexed angle in the first 25 % of the cycle; ``knee_swing_flexion_deg``
  the largest flexion after toe-off.
* ``knee_moment_corr_early``: Pearson correlation of predicted and
  experimental knee moment over 0-25 % of the cycle (loading response);
  ``knee_moment_early_extensor``: whether the predicted knee moment's mean
  over 0-25 % is extensor (positive in OpenSim's convention).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["TERMS", "human_figures", "reflex_criteria", "run_figures", "running_criteria", "walking_criteria"]

#: quantities of the three seed-000 deviation terms
TERMS = {
    "dev_ja": ("hip_flexion", "knee_angle", "ankle_angle"),
    "dev_grf": ("grf_vertical", "grf_ap"),
    "dev_tq": ("hip_moment", "knee_moment", "ankle_moment"),
}


def _humps(stance: np.ndarray) -> list[int]:
    peaks: list[int] = []
    for i in range(1, len(stance) - 1):
        if stance[i] > stance[i - 1] and stance[i] >= stance[i + 1] and stance[i] > 0.3:
            if peaks and stance[peaks[-1] : i + 1].min() > min(stance[peaks[-1]], stance[i]) - 0.05:
                peaks[-1] = i if stance[i] > stance[peaks[-1]] else peaks[-1]
            else:
                peaks.append(i)
    return peaks


#: BW: the least vertical GRF at which ``traction_early`` counts the fore-aft / vertical ratio
TRACTION_MIN_BW = 0.1


def human_figures(model: Any, traj: Any, reference: Any | None = None,
                  *, threshold: float = 20.0) -> dict[str, Any]:
    """The figures of issue 12 for a trajectory's full cycle (see the module docstring)."""
    from paretogait.reference import model_curves

    lay = model.layout()
    W = float(model.weight)
    vertical = lay.contact_channels[1]
    pct = np.asarray(traj.percent, dtype=float)
    fy = traj.channel(lay.sides[0].contact, vertical, cycle=True)
    fyl = traj.channel(lay.sides[1].contact, vertical, cycle=True)
    on = fy > threshold
    off = np.flatnonzero(~on[1:]) + 1
    end = int(off[0]) if off.size else len(fy) - 1
    f0, f1 = fy[end - 1], fy[end]
    toe_off = pct[end - 1] + (f0 - threshold) / (f0 - f1) * (pct[end] - pct[end - 1]) if f0 != f1 else pct[end]
    stance = fy[: end + 1] / W
    peaks = _humps(stance)
    knee = np.degrees(traj.channel("q", lay.side_coordinate(0, "knee"), cycle=True))
    early = pct <= 25.0
    fx = traj.channel(lay.sides[0].contact, lay.contact_channels[0], cycle=True)
    landing = (pct <= 15.0) & (fy >= TRACTION_MIN_BW * W)
    out: dict[str, Any] = {
        "stance_percent": float(toe_off),
        "flight_fraction": float(np.mean(((fy <= threshold) & (fyl <= threshold))[:-1])),
        "grf_peaks_bw": [float(stance[i]) for i in peaks],
        "grf_peak_percent": [float(pct[i]) for i in peaks],
        "grf_max_bw": float(max(fy.max(), fyl.max()) / W),
        "knee_max_deg": float(knee.max()),
        "knee_loading_flexion_deg": float(knee[0] - knee[early].min()),
        "knee_swing_flexion_deg": float(-knee[end:].min()),
        "traction_early": float(np.max(np.abs(fx[landing]) / fy[landing])) if landing.any() else float("nan"),
    }
    pel = lay.base.orientation
    if pel:
        out["pelvis_tilt_mean_deg"] = float(np.degrees(traj.channel("q", pel, cycle=True)).mean())
    if reference is None:
        return out
    names = [q for q in reference if q in model.reference_maps()]
    ref = reference.select(names).resample(pct)
    curves = model_curves(ref, model)
    r2: dict[str, float] = {}
    dev: dict[str, float] = {}
    for q in names:
        signal, channel, mean, sd = curves[q]
        try:
            sim = traj.channel(signal, channel, cycle=True)
        except KeyError:
            continue
        ss_tot = float(np.sum((mean - mean.mean()) ** 2))
        r2[q] = 1.0 - float(np.sum((sim - mean) ** 2)) / ss_tot if ss_tot > 0 else float("nan")
        if sd is not None and np.any(sd > 0):
            dev[q] = float(np.sqrt(np.mean((mean - sim) ** 2)) / np.sqrt(np.mean(sd**2)))
        if q == "knee_moment":
            s, m = sim[early], mean[early]
            out["knee_moment_corr_early"] = float(np.corrcoef(s, m)[0, 1])
            out["knee_moment_corr"] = float(np.corrcoef(sim, mean)[0, 1])
            out["knee_moment_early_extensor"] = bool(s.mean() > 0)
        if q == "pelvis_tilt":
            out["pelvis_tilt_ref_mean_deg"] = float(np.degrees(mean).mean())
    out["r2"] = r2
    out["dev"] = dev
    for term, qs in TERMS.items():
        if all(q in dev for q in qs):
            out[term] = float(np.mean([dev[q] for q in qs]))
    return out


def _f(x: Any, fmt: str = "{:.2f}") -> str:
    if isinstance(x, list):
        return "[" + ", ".join(fmt.format(v) for v in x) + "]"
    return fmt.format(x) if isinstance(x, (int, float)) else str(x)


def walking_criteria(g: dict[str, Any]) -> list[tuple[str, bool, str]]:
    """``(criterion, holds, value)`` for collocation walking (issue 12, "What must hold")."""
    r2, peaks, pp = g.get("r2", {}), g["grf_peaks_bw"], g["grf_peak_percent"]
    nan = float("nan")
    c = [
        ("R^2 hip >= 0.7", r2.get("hip_flexion", nan) >= 0.7, _f(r2.get("hip_flexion", nan))),
        ("R^2 knee >= 0.7", r2.get("knee_angle", nan) >= 0.7, _f(r2.get("knee_angle", nan))),
        ("R^2 ankle >= 0.4", r2.get("ankle_angle", nan) >= 0.4, _f(r2.get("ankle_angle", nan))),
        ("dev_ja <= 3.5", g.get("dev_ja", nan) <= 3.5, _f(g.get("dev_ja", nan))),
        ("vertical GRF: two humps of 0.95-1.35 BW",
         len(peaks) == 2 and all(0.95 <= p <= 1.35 for p in peaks), _f(peaks)),
        ("first hump at 8-25 % of the cycle", bool(pp) and 8.0 <= pp[0] <= 25.0, _f(pp, "{:.0f}")),
        ("no vertical GRF above 1.5 BW", g["grf_max_bw"] <= 1.5, _f(g["grf_max_bw"])),
        ("R^2 vertical GRF >= 0.6", r2.get("grf_vertical", nan) >= 0.6, _f(r2.get("grf_vertical", nan))),
        ("dev_grf <= 3.5", g.get("dev_grf", nan) <= 3.5, _f(g.get("dev_grf", nan))),
        ("knee flexes >= 8 deg in loading response", g["knee_loading_flexion_deg"] >= 8.0,
         _f(g["knee_loading_flexion_deg"], "{:.1f}")),
        ("knee never past 0 deg", g["knee_max_deg"] <= 0.0, _f(g["knee_max_deg"], "{:.1f}")),
        ("swing knee flexion 55-75 deg", 55.0 <= g["knee_swing_flexion_deg"] <= 75.0,
         _f(g["knee_swing_flexion_deg"], "{:.1f}")),
        ("stance 58-64 % of the cycle", 58.0 <= g["stance_percent"] <= 64.0, _f(g["stance_percent"], "{:.1f}")),
        ("knee moment extensor in early stance, corr >= 0.6",
         bool(g.get("knee_moment_early_extensor")) and g.get("knee_moment_corr_early", nan) >= 0.6,
         f"extensor={g.get('knee_moment_early_extensor')}, corr {_f(g.get('knee_moment_corr_early', nan))}"),
        ("dev_tq <= 3.5", g.get("dev_tq", nan) <= 3.5, _f(g.get("dev_tq", nan))),
    ]
    return c


#: A half cycle within this (s) of a duration bound sits at the bound.
AT_BOUND = 1e-3


def running_criteria(g: dict[str, Any], *, half_cycle: float | None = None,
                     duration_bounds: tuple[float, float] | None = None) -> list[tuple[str, bool, str]]:
    """``(criterion, holds, value)`` for collocation running (issue 12, "What must hold").

    With ``half_cycle`` (s, the solve's ``info["half_cycle_duration"]``) and the
    solver's ``duration_bounds`` (s) also "half cycle not at a duration bound"
    (further than :data:`AT_BOUND` from both).
    """
    peaks, pp = g["grf_peaks_bw"], g["grf_peak_percent"]
    top = int(np.argmax(peaks)) if peaks else -1
    stance = g["stance_percent"]
    mid = top >= 0 and 0.25 * stance <= pp[top] <= 0.75 * stance
    return [
        ("flight phase", g["flight_fraction"] > 0.0, _f(g["flight_fraction"])),
        ("swing knee flexion >= 90 deg", g["knee_swing_flexion_deg"] >= 90.0,
         _f(g["knee_swing_flexion_deg"], "{:.1f}")),
        ("active GRF peak 2.2-3.0 BW in mid-stance",
         top >= 0 and 2.2 <= peaks[top] <= 3.0 and mid, f"{_f(peaks)} at {_f(pp, '{:.0f}')} %"),
        ("any impact peak lower than the active peak",
         top >= 0 and all(p < peaks[top] for i, p in enumerate(peaks) if i != top), _f(peaks)),
    ] + ([] if half_cycle is None or duration_bounds is None else [
        ("half cycle not at a duration bound",
         duration_bounds[0] + AT_BOUND < half_cycle < duration_bounds[1] - AT_BOUND,
         f"{half_cycle:.3f} s in [{duration_bounds[0]:g}, {duration_bounds[1]:g}]"),
    ])


def run_figures(model: Any, time: Any, q: Any, coordinate_names: Any, grf_r: Any, grf_l: Any,
                *, skip: float = 1.0) -> dict[str, Any]:
    """Figures of a forward simulation's raw samples (e.g. the reflex solver's 1 kHz record).

    ``q`` has shape ``(n, nq)`` in ``coordinate_names`` order, ``grf_r``/``grf_l``
    ``(n, 2)`` as ``(fore-aft, vertical)`` N.  The first ``skip`` seconds (the
    start from a posture) are left out.  Degrees, knee flexion negative:
    ``knee_max_deg`` (most extended), ``knee_flexion_max_deg`` (most flexed),
    ``grf_max_bw`` (highest raw vertical GRF of either foot), ``pelvis_tilt_mean_deg``.
    """
    lay = model.layout()
    t = np.asarray(time, dtype=float)
    keep = t >= t[0] + skip
    names = list(coordinate_names)
    knee = np.degrees(np.asarray(q)[keep, names.index(lay.side_coordinate(0, "knee"))])
    tilt = np.degrees(np.asarray(q)[keep, names.index(lay.base.orientation)])
    fy = np.maximum(np.asarray(grf_r)[keep, 1], np.asarray(grf_l)[keep, 1])
    return {
        "knee_max_deg": float(knee.max()),
        "knee_flexion_max_deg": float(-knee.min()),
        "grf_max_bw": float(fy.max() / float(model.weight)),
        "pelvis_tilt_mean_deg": float(tilt.mean()),
    }


def reflex_criteria(g: dict[str, Any], *, running: bool, speeds: tuple[float, float], target: float,
                    ref_tilt_mean_deg: float | None = None) -> list[tuple[str, bool, str]]:
    """``(criterion, holds, value)`` for reflex walking / running (issue 12), ``g`` from :func:`run_figures`.

    ``speeds``: the mean speeds of the two halves of the run; ``target`` the study's speed.
    """
    ok_speed = all(abs(v - target) <= 0.1 * target for v in speeds)
    out = [("speed within 10 % in both halves", ok_speed, _f(list(speeds)))]
    if running:
        tilt = ref_tilt_mean_deg
        out += [
            ("knee flexion >= 80 deg", g["knee_flexion_max_deg"] >= 80.0, _f(g["knee_flexion_max_deg"], "{:.1f}")),
            ("vertical GRF <= 3.5 BW raw", g["grf_max_bw"] <= 3.5, _f(g["grf_max_bw"])),
            ("pelvis tilt within 20 deg of the reference mean",
             tilt is not None and abs(g["pelvis_tilt_mean_deg"] - tilt) <= 20.0,
             f"{g['pelvis_tilt_mean_deg']:.1f} vs {_f(tilt, '{:.1f}')}"),
        ]
    else:
        out += [
            ("knee flexion >= 45 deg", g["knee_flexion_max_deg"] >= 45.0, _f(g["knee_flexion_max_deg"], "{:.1f}")),
            ("vertical GRF peaks <= 1.6 BW raw", g["grf_max_bw"] <= 1.6, _f(g["grf_max_bw"])),
            ("knee never past +5 deg", g["knee_max_deg"] <= 5.0, _f(g["knee_max_deg"], "{:.1f}")),
        ]
    return out
