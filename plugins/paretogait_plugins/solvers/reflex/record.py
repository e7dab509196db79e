"""From a forward simulation to the study record: signals, a steady gait cycle, gait figures.

The record has the same signals as a collocation solve (every signal the
model names, from the CasADi view's ``signals`` function at the recorded
states), except the ground reaction forces, which are MuJoCo's (the contact
model that produced the motion).  ``qddot`` is the central difference of
``qdot`` on the simulation grid.  The trajectory keeps every
``record_every``-th simulation step; objectives integrate over it.

Gait cycle: the heel strikes of the layout's first side (the right leg of
gait2d) are the upward crossings of ``contact_threshold`` by that foot's
vertical GRF; the cycle stored on the percent grid (0, 1, ..., 100 %, 0 % =
that heel strike, as in the reference data) is the last complete cycle, the
most settled one.  ``SimulationResult.grf_r`` / ``grf_l`` hold the first /
second side's GRF; they are recorded under the sides' contact signal names.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from paretogait.records import Trajectory

from .simulate import SimulationResult

__all__ = ["FastSignals", "contact_mask", "gait_figures", "heel_strikes", "raw_flight_fraction", "signals_function",
           "trajectory_from_simulation"]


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


def raw_flight_fraction(fy_r: np.ndarray, fy_l: np.ndarray, threshold: float) -> float:
    """Fraction of the samples in which both feet's vertical GRF are at most ``threshold`` (no debouncing).

    :func:`contact_mask` fills off-gaps under 50 ms (MuJoCo's contact chatter), which also hides
    the 20-40 ms hops of a bouncing stance; a walk has no sample with both feet off.
    """
    return float(np.mean((np.asarray(fy_r, dtype=float) <= threshold) & (np.asarray(fy_l, dtype=float) <= threshold)))


def heel_strikes(t: np.ndarray, fy: np.ndarray, threshold: float, min_gap: float = 0.05,
                 on: np.ndarray | None = None) -> np.ndarray:
    """Times at which the (debounced, :func:`contact_mask`) foot contact starts, after at least ``min_gap`` off.

    ``on``: that mask, when the caller has it.
    """
    if on is None:
        on = contact_mask(t, fy, threshold, min_gap)
    i = np.flatnonzero(~on[:-1] & on[1:])
    fy = np.asarray(fy, dtype=float)
    den = np.where(fy[i + 1] != fy[i], fy[i + 1] - fy[i], 1.0)
    frac = np.clip((threshold - fy[i]) / den, 0.0, 1.0)
    return t[i] + frac * (t[i + 1] - t[i])



def _from_simulation(model: Any, res: SimulationResult) -> dict[str, np.ndarray]:
    """Signals the simulation records itself (the forward view's contact forces, the applied muscle forces)."""
    first, second = (s.contact for s in model.layout().sides)
    return {first: res.grf_r, second: res.grf_l, "F_muscle": res.F}


def signals_function(model: Any, names: tuple[str, ...] | None = None) -> tuple[Any, list[str]]:
    """The CasADi view's ``signals`` restricted to ``names`` (all when ``None``), and its output names.

    Restricting matters in the CMA-ES loop: the full set costs about as much
    as the simulation itself, the metabolic rate alone a fraction of it.
    """
    import casadi as ca

    view = model.casadi_view()
    full = view.functions["signals"]
    all_names = list(view.signal_names)
    if names is None:
        return full, all_names
    unknown = sorted(set(names) - set(all_names))
    if unknown:
        raise KeyError(f"model has no signal(s) {unknown}")
    keep = [n for n in all_names if n in names]
    syms = [ca.SX.sym(full.name_in(i), full.size1_in(i)) for i in range(full.n_in())]
    outs = full.call(syms)
    return ca.Function("signals_subset", syms, [outs[all_names.index(n)] for n in keep], full.name_in(), keep,
                       {"allow_duplicate_io_names": True}), keep


class FastSignals:
    """Signals ``names`` of a simulation through the model's ``signals`` function compiled to C (the CMA-ES loop's path).

    What the simulation records itself (``q``, ``qdot``, ``a``, ``e``,
    ``a_torque``, ``e_torque``, the applied muscle forces ``F_muscle``, the
    extra muscle states ``s``/``sdot`` and MuJoCo's ``grf_r``/``grf_l``) is copied; every other signal comes from the
    CasADi view's ``signals`` function restricted to those names
    (:func:`signals_function`), generated as C and compiled once
    (:func:`paretogait.codegen.compile_function`, cached on disk), evaluated
    at each kept state.  The same definition as :func:`_signals`'s CasADi
    path, so equal to it to round-off (tested), and several times cheaper
    than evaluating the CasADi Function per node.
    """

    def __init__(self, model: Any, names: tuple[str, ...]) -> None:
        from paretogait.codegen import compile_function

        self.names = tuple(names)
        computed = tuple(n for n in self.names if n not in _RECORDED)
        self.computed = computed
        self._fn = None
        if computed:
            f, keep = signals_function(model, computed)
            self._fn = compile_function(f, name="signals_subset")
            self._keep = keep

    def __call__(self, res: SimulationResult, keep: np.ndarray) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for k in self.names:
            if k in _RECORDED:
                out[k] = getattr(res, _RECORDED[k])[keep].T.copy()
        if self._fn is not None:
            cf = self._fn
            inputs = _signal_inputs(res, keep)
            X = np.zeros((keep.size, cf.n_in))
            for name, (off, shape) in cf.inputs.items():
                X[:, off : off + shape[0]] = inputs[name]
            Y = cf.call_rows(X)
            for name, (off, shape) in cf.outputs.items():
                out[name] = np.ascontiguousarray(Y[:, off : off + shape[0] * shape[1]].T)
        return out


#: Signal name -> the SimulationResult field the simulation records it in.
_RECORDED = {"q": "q", "qdot": "qdot", "a": "a", "e": "e", "a_torque": "a_torque", "e_torque": "e_torque",
             "F_muscle": "F", "grf_r": "grf_r", "grf_l": "grf_l", "s": "s", "sdot": "sdot"}


def _signal_inputs(res: SimulationResult, keep: np.ndarray) -> dict[str, np.ndarray]:
    """Inputs of the ``signals`` function at the kept rows (n x size each); ``qddot`` by central differences,
    ``s``/``sdot`` the extra muscle states and the rate of their step (n x 0 for a model without)."""
    dt = res.time[1] - res.time[0] if len(res.time) > 1 else 1.0
    qddot = np.gradient(res.qdot, dt, axis=0) if len(res.time) > 1 else np.zeros_like(res.qdot)
    return {"q": res.q[keep], "qdot": res.qdot[keep], "qddot": qddot[keep], "a": res.a[keep], "e": res.e[keep],
            "a_torque": res.a_torque[keep], "e_torque": res.e_torque[keep],
            "s": _rows(res.s, len(res.time))[keep], "sdot": _rows(res.sdot, len(res.time))[keep]}


def _rows(x: np.ndarray, n: int) -> np.ndarray:
    """``x`` as an ``(n, k)`` array (a result without muscle states holds ``(0, 0)``)."""
    x = np.asarray(x, dtype=float)
    return x if x.shape[0] == n else np.zeros((n, 0))


def _signals(model: Any, res: SimulationResult, keep: np.ndarray, fn: Any = None) -> dict[str, np.ndarray]:
    if isinstance(fn, FastSignals):
        return fn(res, keep)
    f_all, names = fn if fn is not None else signals_function(model)
    inputs = _signal_inputs(res, keep)
    n = keep.size
    outs = f_all.map(n)(**{k: v.T for k, v in inputs.items()})
    outs = [outs[k] for k in f_all.name_out()]
    sig = {name: np.asarray(v, dtype=float).reshape(-1, n) for name, v in zip(names, outs)}
    recorded = _from_simulation(model, res)
    for name in recorded:
        if fn is None or name in sig:  # MuJoCo's contact and the applied forces, not the CasADi view's
            sig[name] = recorded[name][keep].T.copy()
    return sig


def gait_figures(model: Any, t: np.ndarray, grf_r: np.ndarray, grf_l: np.ndarray, threshold: float,
                 hs: np.ndarray | None = None) -> dict[str, float]:
    """Cycle figures of the last complete right-heel-strike cycle (NaN where there is none).

    ``hs``: the right heel strikes (:func:`heel_strikes`), when the caller has them.
    """
    fy_r, fy_l = grf_r[:, 1], grf_l[:, 1]
    if hs is None:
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
    for a, b in itertools.pairwise(hs):
        s = (t >= a) & (t < b)
        flights.append(bool(np.any(~on_r_all[s] & ~on_l_all[s])))
    out["flight_in_every_cycle"] = float(all(flights[1:]) if len(flights) > 1 else flights[0])
    return out


def trajectory_from_simulation(
    model: Any,
    res: SimulationResult,
    *,
    record_every: int = 5,
    contact_threshold: float = 20.0,
    signals: Any = None,
) -> tuple[Trajectory, dict[str, float]]:
    """The :class:`Trajectory` of a simulation and its gait figures (see the module docstring).

    ``signals``: a :func:`signals_function` pair or a :class:`FastSignals` to
    record only some signals (the CMA-ES loop); ``None`` records all of them
    (the study record).
    """
    n = len(res.time)
    if n < 2:
        raise ValueError("a simulation of fewer than two steps has no trajectory")
    keep = np.arange(0, n, max(1, int(record_every)))
    if keep[-1] != n - 1:
        keep = np.r_[keep, n - 1]
    sig = _signals(model, res, keep, signals)
    info_sig = model.signals()
    labels = {k: info_sig[k].labels for k in sig}
    units = {k: info_sig[k].unit for k in sig}
    t = res.time[keep]
    hs = heel_strikes(res.time, res.grf_r[:, 1], contact_threshold)
    figures = gait_figures(model, res.time, res.grf_r, res.grf_l, contact_threshold, hs)
    figures["time_reached"] = float(res.time_reached)
    figures["mean_speed"] = float(res.mean_speed)
    percent = cycle = None
    if hs.size >= 2:
        percent = np.linspace(0.0, 100.0, 101)
        tq = hs[-2] + percent / 100.0 * (hs[-1] - hs[-2])
        cycle = {k: np.vstack([np.interp(tq, t, row) for row in v]) for k, v in sig.items()}
        # the GRFs of the cycle from the full-rate simulation (impacts are short)
        first, second = (s.contact for s in model.layout().sides)
        for side, arr in ((first, res.grf_r), (second, res.grf_l)):
            cycle[side] = np.vstack([np.interp(tq, res.time, arr[:, j]) for j in range(2)])
    traj = Trajectory(
        time=t, signals=sig, distance=float(res.distance), labels=labels, units=units,
        percent=percent, cycle=cycle or {},
    )
    return traj, figures
