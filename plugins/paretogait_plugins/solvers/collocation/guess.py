"""Initial guesses for the half-cycle problem.

* ``standing``: the model upright at its standing height, moving forward at
  the prescribed speed, all activations 0.1 (model-only);
* ``random``: ``standing`` plus seeded uniform perturbations of the joint
  angles and activations (a quasi-random guess, as in Falisse et al. 2019);
* ``reference``: joint angles from reference data (the right-leg curves of
  the first half of the cycle; the left leg is the right shifted by 50 %),
  velocities by differentiation (data-informed).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["GUESSES", "initial_guess", "standing_height"]

GUESSES = ("standing", "random", "reference")


def standing_height(model: Any, q: np.ndarray) -> float:
    """Height of the floating base at which the lowest contact point just touches the ground."""
    lay = model.layout()
    q = np.array(q, dtype=float)
    q[lay.index(lay.base.vertical)] = 0.0
    clearance = model.casadi_view().functions["kinematics"](q=q)["clearance"]
    return float(-np.min(np.asarray(clearance)))


def _flight_shaped_height(standing: np.ndarray, reference: Any, N: int) -> np.ndarray:
    """Pelvis height of a running guess: lower under load, a bump in flight.

    Only for references with a flight phase (both feet below 0.05 BW at some
    point of the half cycle); otherwise the standing height minus 1 cm is
    kept.  With the constant height a running guess keeps a foot in the
    ground all cycle, and IPOPT crept (170 iterations, not converged in
    335 s); with this shape the same problem converged in 120-190 iterations
    (15-24 s) (measured 2026-12-13, docs/collocation.md).
    """
    if "grf_vertical" not in reference:
        return standing - 0.01
    pct = np.linspace(0.0, 50.0, N + 1)
    curve = reference.get("grf_vertical")
    load = np.asarray(curve.resample(pct).mean) + np.asarray(curve.resample(pct + 50.0).mean)
    flight = load < 0.05
    if not flight.any():
        return standing - 0.01
    ty = standing - 0.005 - 0.02 * load / load.max()
    idx = np.flatnonzero(flight)
    a, z = max(idx[0] - 1, 0), min(idx[-1] + 1, N)
    s = (np.arange(a, z + 1) - a) / max(z - a, 1)
    ty[a : z + 1] = ty[a] + (ty[z] - ty[a]) * s + 0.03 * 4 * s * (1 - s)
    return ty


def initial_guess(kind: str, model: Any, *, N: int, speed: float, T: float, seed: int = 0,
                  reference: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """States ``X (nx, N+1)`` and controls ``U (nu, N+1)`` of an initial guess."""
    lay = model.layout()
    names = lay.coordinate_names
    nq, nm, na = lay.nq, lay.nm, lay.na
    itx, ity = lay.index(lay.base.forward), lay.index(lay.base.vertical)
    t = np.linspace(0.0, T, N + 1)
    q = np.zeros((nq, N + 1))
    q[itx] = speed * t
    if kind == "reference":
        if reference is None:
            raise ValueError("the 'reference' initial guess needs a [reference] in the study")
        percent_half = np.linspace(0.0, 50.0, N + 1)
        perm, sign = model.mirror.perm_sign("q")
        for quantity, ref_map in model.reference_maps().items():
            if ref_map.signal != "q" or quantity not in reference:
                continue
            curve = reference.get(quantity)
            right = np.asarray(curve.resample(percent_half).mean) * ref_map.scale + ref_map.offset
            i = names.index(ref_map.channel)
            q[i] = right
            j = int(perm[i])  # the same coordinate on the other side
            if j != i:
                left = np.asarray(curve.resample(percent_half + 50.0).mean)
                q[j] = sign[j] * (left * ref_map.scale + ref_map.offset)
    elif kind not in ("standing", "random"):
        raise ValueError(f"unknown initial guess {kind!r}; use one of {GUESSES}")
    a = np.full((nm, N + 1), 0.1)
    if kind == "random":
        rng = np.random.default_rng(seed)
        for j, name in enumerate(names):
            if j not in (itx, ity):
                q[j] += rng.uniform(-0.15, 0.15)
        a = np.clip(a + rng.uniform(-0.05, 0.15, size=(nm, 1)), 0.02, 1.0) * np.ones((1, N + 1))
    q[ity] = np.array([standing_height(model, q[:, k]) for k in range(N + 1)]) - 0.01
    if kind == "reference":
        q[ity] = _flight_shaped_height(q[ity] + 0.01, reference, N)
    qdot = np.gradient(q, t, axis=1) if N > 1 else np.zeros_like(q)
    qdot[itx] = speed
    qddot = np.gradient(qdot, t, axis=1) if N > 1 else np.zeros_like(q)
    at = np.zeros((na, N + 1))
    s, sdot = muscle_state_guess(model, q, qdot, a, t)
    X = np.vstack([q, qdot, a, at, s])
    U = np.vstack([qddot, a.copy(), np.zeros((na, N + 1)), sdot])
    return X, U


def muscle_state_guess(model: Any, q: np.ndarray, qdot: np.ndarray, a: np.ndarray,
                       t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The model's extra muscle states at every node (its ``muscle_state_initial``) and their rates
    (by differentiation, within the layout's bounds); ``(0, N+1)`` arrays for a model without."""
    lay = model.layout()
    n = q.shape[1]
    if lay.ns == 0:
        return np.zeros((0, n)), np.zeros((0, n))
    f = model.casadi_view().functions["muscle_state_initial"].map(n)
    s = np.asarray(f(q=q, qdot=qdot, a=a)["s"], dtype=float)
    sl, su, _, dl, du, _ = lay.muscle_state_bounds()
    s = np.clip(s, sl[:, None], su[:, None])
    sdot = np.gradient(s, t, axis=1) if n > 2 else np.zeros_like(s)
    return s, np.clip(sdot, dl[:, None], du[:, None])
