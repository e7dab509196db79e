"""From a forward simulation to the study record: signals, a steady gait cycle, gait figures.

The record has the same signals as a collocation solve (every signal the
model names, from the CasADi view's ``signals`` function at the recorded
states), except the ground reaction forces, which are MuJoCo's (the contact
model that produced the motion).  ``qddot`` is the central difference of
``qdot`` on the simulation grid.  The trajectory keeps every
``record_every``-th simulation step; objectives integrate over it.

Gait cycle: the right heel strikes are the upward crossings of
``contact_threshold`` by the right vertical GRF; the cycle stored on the
percent grid (0, 1, ..., 100 %, 0 % = right heel strike, as in the reference
data) is the last complete cycle, the most settled one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from paretogait.records import Trajectory

from .simulate import SimulationResult

__all__ = ["contact_mask", "heel_strikes", "trajectory_from_simulation", "gait_figures"]


def contact_mask(t: np.ndarray, fy: np.ndarray, threshold: float, min_gap: float = 0.05) -> np.ndarray:
    """Foot-on-ground mask: ``fy > threshold``, with off-gaps shorter than ``min_gap`` (s) filled.

    MuJoCo's soft contact chatters around the threshold for a few
    milliseconds at touch-down and toe-off; without this, one heel strike
    would count as several.
    """
    on = np.asarray(fy, dtype=float) > threshold
    if on.size < 3:
        return on
    d = np.diff(on.astype(np.int8))
    offs = np.flatnonzero(d == -1) + 1  # first off sample
    ons = np.flatnonzero(d == 1) + 1  # first on sample
    out = on.copy()
    for i0 in offs:
        later = ons[ons > i0]
        if later.size and t[later[0]] - t[i0] < min_gap:
            out[i0 : later[0]] = True
    return out


def heel_strikes(t: np.ndarray, fy: np.ndarray, threshold: float, min_gap: float = 0.05) -> np.ndarray:
    """Times at which the (debounced, :func:`contact_mask`) foot contact starts, after at least ``min_gap`` off."""
    on = contact_mask(t, fy, threshold, min_gap)
    i = np.flatnonzero(~on[:-1] & on[1:])
    fy = np.asarray(fy, dtype=float)
    den = np.where(fy[i + 1] != fy[i], fy[i + 1] - fy[i], 1.0)
    frac = np.clip((threshold - fy[i]) / den, 0.0, 1.0)
    return t[i] + frac * (t[i + 1] - t[i])


def _signals(model: Any, res: SimulationResult, keep: np.ndarray) -> dict[str, np.ndarray]:
    view = model.casadi_view()
    dt = res.time[1] - res.time[0] if len(res.time) > 1 else 1.0
    qddot = np.gradient(res.qdot, dt, axis=0) if len(res.time) > 1 else np.zeros_like(res.qdot)
    n = keep.size
    f = view.functions["signals"].map(n)
    outs = f(res.q[keep].T, res.qdot[keep].T, qddot[keep].T, res.a[keep].T, res.e[keep].T,
             res.a_torque[keep].T, res.e_torque[keep].T)
    names = view.info["signal_names"]
    sig = {name: np.asarray(v, dtype=float).reshape(-1, n) for name, v in zip(names, outs)}
    sig["grf_r"] = res.grf_r[keep].T.copy()  # MuJoCo's contact, not the CasADi view's
    sig["grf_l"] = res.grf_l[keep].T.copy()
    sig["F_muscle"] = res.F[keep].T.copy()
    return sig


def gait_figures(model: Any, t: np.ndarray, grf_r: np.ndarray, grf_l: np.ndarray, threshold: float) -> dict[str, float]:
    """Cycle figures of the last complete right-heel-strike cycle (NaN where there is none)."""
    fy_r, fy_l = grf_r[:, 1], grf_l[:, 1]
    hs = heel_strikes(t, fy_r, threshold)
    out = {
        "n_heel_strikes": float(hs.size),
        "cycle_duration": float("nan"),
        "stance_fraction": float("nan"),
        "flight_fraction": float("nan"),
        "peak_vertical_grf_bw": float("nan"),
        "flight_in_every_cycle": float("nan"),
    }
    if hs.size < 2:
        return out
    t0, t1 = hs[-2], hs[-1]
    sel = (t >= t0) & (t < t1)
    on_r_all, on_l_all = contact_mask(t, fy_r, threshold), contact_mask(t, fy_l, threshold)
    on_r, on_l = on_r_all[sel], on_l_all[sel]
    out["cycle_duration"] = float(t1 - t0)
    out["stance_fraction"] = float(on_r.mean())
    out["flight_fraction"] = float((~on_r & ~on_l).mean())
    out["peak_vertical_grf_bw"] = float(fy_r[sel].max() / model.weight)
    flights = []
    for a, b in zip(hs[:-1], hs[1:]):
        s = (t >= a) & (t < b)
        flights.append(bool(np.any(~on_r_all[s] & ~on_l_all[s])))
    out["flight_in_every_cycle"] = float(all(flights[1:]) if len(flights) > 1 else flights[0])
    return out


def trajectory_from_simulation(
    model: Any, res: SimulationResult, *, record_every: int = 5, contact_threshold: float = 20.0
) -> tuple[Trajectory, dict[str, float]]:
    """The :class:`Trajectory` of a simulation and its gait figures (see the module docstring)."""
    n = len(res.time)
    if n < 2:
        raise ValueError("a simulation of fewer than two steps has no trajectory")
    keep = np.arange(0, n, max(1, int(record_every)))
    if keep[-1] != n - 1:
        keep = np.r_[keep, n - 1]
    sig = _signals(model, res, keep)
    info_sig = model.signals()
    labels = {k: info_sig[k].labels for k in sig}
    units = {k: info_sig[k].unit for k in sig}
    t = res.time[keep]
    figures = gait_figures(model, res.time, res.grf_r, res.grf_l, contact_threshold)
    figures["time_reached"] = float(res.time_reached)
    figures["mean_speed"] = float(res.mean_speed)
    percent = cycle = None
    hs = heel_strikes(res.time, res.grf_r[:, 1], contact_threshold)
    if hs.size >= 2:
        percent = np.linspace(0.0, 100.0, 101)
        tq = hs[-2] + percent / 100.0 * (hs[-1] - hs[-2])
        cycle = {k: np.vstack([np.interp(tq, t, row) for row in v]) for k, v in sig.items()}
        # the GRFs of the cycle from the full-rate simulation (impacts are short)
        for side, arr in (("grf_r", res.grf_r), ("grf_l", res.grf_l)):
            cycle[side] = np.vstack([np.interp(tq, res.time, arr[:, j]) for j in range(2)])
    traj = Trajectory(
        time=t, signals=sig, distance=float(res.distance), labels=labels, units=units,
        percent=percent, cycle=cycle or {},
    )
    return traj, figures
