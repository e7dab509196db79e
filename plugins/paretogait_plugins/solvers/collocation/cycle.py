"""From a solved half cycle to the record: signals, full cycle, gait events.

The second half of the cycle is the first half mirrored (left and right
swapped, the forward base coordinate and the centre of mass shifted by the
half-cycle distance).  The full cycle is then rotated so that 0 % is the
heel strike of the layout's first side (the first upward crossing of
``contact_threshold`` by that foot's vertical GRF), as in the reference
data, and resampled on 0, 1, ..., 100 %.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from paretogait.records import Trajectory

__all__ = ["build_trajectory", "full_cycle", "gait_events", "half_cycle_signals"]


def drifting(model: Any) -> set[tuple[str, str]]:
    """(signal, channel) pairs that advance by the distance travelled: the forward base
    coordinate and the forward component (first channel) of the centre of mass."""
    return {("q", model.layout().base.forward), ("com", model.signals()["com"].labels[0])}


def half_cycle_signals(fn: dict[str, Any], X: np.ndarray, U: np.ndarray) -> dict[str, np.ndarray]:
    """Every named signal at the mesh nodes, as ``(channels, N+1)`` arrays."""
    outs = fn["signals"].map(X.shape[1])(X, U)
    return {name: np.asarray(v, dtype=float) for name, v in zip(fn["names"], outs)}


def mirror_signal(model: Any, name: str, labels: tuple[str, ...], value: np.ndarray,
                  shift: float) -> tuple[str, np.ndarray]:
    """The value of signal ``name`` on the other side (and its name there)."""
    mir = model.mirror
    other = mir.swap_name(name)
    drift = drifting(model)
    try:
        perm, sign = mir.perm_sign(name)
        out = sign[:, None] * value[perm]
    except KeyError:
        swapped = [mir.swap_name(lab) for lab in labels]
        perm = [labels.index(s) if s in labels else i for i, s in enumerate(swapped)]
        out = value[perm]
    out = np.array(out, dtype=float)
    for i, lab in enumerate(labels):
        if (name, lab) in drift:
            out[i] += shift
    return other, out


def full_cycle(model: Any, signals: dict[str, np.ndarray], t: np.ndarray, distance: float,
               labels: dict[str, tuple[str, ...]]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Time ``(2N+1,)`` and signals of the full cycle from the half-cycle nodes."""
    T = float(t[-1])
    t_full = np.concatenate([t, T + t[1:]])
    second: dict[str, np.ndarray] = {}
    for name, value in signals.items():
        other, mirrored = mirror_signal(model, name, labels[name], value, distance)
        second[other] = mirrored
    full = {}
    for name, value in signals.items():
        full[name] = np.concatenate([value, second[name][:, 1:]], axis=1)
    return t_full, full


def gait_events(t: np.ndarray, fy_right: np.ndarray, threshold: float) -> dict[str, float]:
    """Right heel strike time, stance fraction and flight fraction of a periodic cycle."""
    period = float(t[-1] - t[0])
    on = fy_right > threshold
    stance = float(np.trapezoid(on.astype(float), t) / period)
    t_hs = float(t[0])
    for i in range(1, len(t)):
        if fy_right[i - 1] <= threshold < fy_right[i]:
            frac = (threshold - fy_right[i - 1]) / (fy_right[i] - fy_right[i - 1])
            t_hs = float(t[i - 1] + frac * (t[i] - t[i - 1]))
            break
    return {"heel_strike_time": t_hs, "stance_fraction": stance}


def resample_cycle(t: np.ndarray, value: np.ndarray, t0: float, percent: np.ndarray,
                   drift: np.ndarray) -> np.ndarray:
    """Values at ``t0 + percent% of the period`` on a periodic signal with a linear drift."""
    period = float(t[-1] - t[0])
    tq = t0 + percent / 100.0 * period
    rate = drift[:, None] / period
    periodic = value - rate * (t - t[0])[None, :]
    wrapped = t[0] + np.mod(tq - t[0], period)
    out = np.vstack([np.interp(wrapped, t, row) for row in periodic])
    return out + rate * (tq - t[0])[None, :]


def build_trajectory(model: Any, fn: dict[str, Any], X: np.ndarray, U: np.ndarray, T: float,
                     speed: float, *, contact_threshold: float) -> tuple[Trajectory, dict[str, float]]:
    """The :class:`Trajectory` of a solved half cycle, and gait-event figures."""
    N = X.shape[1] - 1
    t = np.linspace(0.0, T, N + 1)
    signals = half_cycle_signals(fn, X, U)
    info_sig = model.signals()
    labels = {n: info_sig[n].labels for n in signals}
    units = {n: info_sig[n].unit for n in signals}
    distance = speed * T
    t_full, full = full_cycle(model, signals, t, distance, labels)
    lay = model.layout()
    first, second = lay.sides[0].contact, lay.sides[1].contact
    vertical = lay.contact_channels[1]
    fy = full[first][labels[first].index(vertical)]
    events = gait_events(t_full, fy, contact_threshold)
    percent = np.linspace(0.0, 100.0, 101)
    cycle = {}
    moving = drifting(model)
    for name, value in full.items():
        drift = np.array([2 * distance if (name, lab) in moving else 0.0 for lab in labels[name]])
        cycle[name] = resample_cycle(t_full, value, events["heel_strike_time"], percent, drift)
    nq = lay.nq
    depth = np.asarray(fn["contact"].map(N + 1)(q=X[:nq], qdot=X[nq : 2 * nq])["depth"])
    events["max_penetration"] = float(max(depth.max(), 0.0))
    fyc = cycle[first][labels[first].index(vertical)] / model.weight
    events["peak_vertical_grf_bw"] = float(fyc.max())
    fyl = cycle[second][labels[second].index(vertical)] / model.weight
    events["flight_fraction"] = float(np.mean((fyc * model.weight <= contact_threshold)
                                              & (fyl * model.weight <= contact_threshold)))
    traj = Trajectory(time=t, signals=signals, distance=distance, labels=labels, units=units,
                      percent=percent, cycle=cycle)
    return traj, events
