"""The two views' foot-ground contact side by side: a rigid, flat-footed body at rest and dropped.

Used by ``tests/models/test_gait2d_contact.py`` and
``tests/benchmarks/calibrate_mujoco_contact.py`` to check (and calibrate) that
the MuJoCo view's soft contact carries the body as the CasADi view's smooth
Hunt-Crossley law does.  The body is the model with every hinge locked: upright,
the feet flat (the bottoms of the first and last sphere of each foot level),
its centre of mass above the mean position of the foot spheres, so that a
uniform load on all spheres balances it; it moves vertically only (MuJoCo:
pelvis x and tilt held by their joint ranges, CasADi: the vertical equation).

Forces in N, depths in m; ``load`` is an extra vertical load in body weights
(applied as a larger gravity, i.e. at the centre of mass).  Friction: the steady
slip speed of the standing body pushed forward by a horizontal force (MuJoCo:
x free, tilt held).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["casadi_drop", "casadi_rest_depth", "casadi_slip_speed", "compare_drops", "flat_stance", "mujoco_drop",
           "mujoco_rest_depth", "mujoco_slip_speed"]


def flat_stance(model: Any) -> np.ndarray:
    """``q`` of the upright flat-footed body, the lowest sphere touching the ground."""
    from scipy.optimize import brentq

    view = model.casadi_view()
    P = model.parameters()
    c = list(P.coordinates)
    tilt_c = P.base_coordinates[2]
    right = [k for k, s in enumerate(P.spheres) if s.side == P.spheres[0].side]
    kin = view.functions["kinematics"]

    def foot_angle_pose(tilt: float, phi: float) -> np.ndarray:
        q = np.zeros(len(c))
        q[c.index(tilt_c)] = tilt
        for side in ("r", "l"):
            q[c.index(P.name(f"ankle_angle_{side}"))] = phi - tilt
        return q

    def bottoms(q: np.ndarray) -> np.ndarray:
        return np.asarray(kin(q=q)["clearance"]).ravel()

    # the ankle angle that levels the first and last right sphere (tilt 0), then the tilt that puts the COM
    # above the mean sphere position with the feet kept flat
    phi = brentq(lambda a: bottoms(foot_angle_pose(0.0, a))[right[-1]] - bottoms(foot_angle_pose(0.0, a))[right[0]],
                 -0.5, 0.5)

    def com_offset(tilt: float) -> float:
        out = kin(q=foot_angle_pose(tilt, phi))
        return float(out["com"][0]) - float(np.mean(np.asarray(out["sphere_pos"])[0, right]))

    q = foot_angle_pose(brentq(com_offset, -0.5, 0.5), phi)
    q[c.index(P.base_coordinates[1])] -= float(bottoms(q).min())
    return q


def _vertical_force(model: Any, q0: np.ndarray, y: float, vy: float) -> float:
    P = model.parameters()
    iy = list(P.coordinates).index(P.base_coordinates[1])
    q, qd = q0.copy(), np.zeros_like(q0)
    q[iy], qd[iy] = y, vy
    out = model.casadi_view().functions["contact"](q=q, qdot=qd)
    return float(np.sum(np.asarray(out["f_sphere"])[1]))


def casadi_rest_depth(model: Any, q0: np.ndarray, load: float = 0.0) -> float:
    """Sinkage (m) at which the CasADi view's spheres carry ``(1 + load)`` body weights at rest."""
    from scipy.optimize import brentq

    P = model.parameters()
    y0 = float(q0[list(P.coordinates).index(P.base_coordinates[1])])
    target = (1.0 + load) * P.total_mass * P.gravity
    return y0 - brentq(lambda y: _vertical_force(model, q0, y, 0.0) - target, y0 - 0.1, y0)


def _locked_mujoco(model: Any, q0: np.ndarray, load: float) -> tuple[Any, Any, Any]:
    import mujoco

    P = model.parameters()
    locked = {name: float(q0[i]) for i, name in enumerate(P.coordinates) if name not in P.base_coordinates}
    mv = model.mujoco_view(locked=locked)
    m = mv.model
    for name in (P.base_coordinates[0], P.base_coordinates[2]):  # hold x and tilt: vertical motion only
        j = m.joint(name).id
        m.jnt_limited[j] = 1
        m.jnt_range[j] = [q0[list(P.coordinates).index(name)]] * 2
    m.opt.gravity[2] = -(1.0 + load) * P.gravity
    return mv, m, mujoco.MjData(m)


def _sinkage(model: Any, mv: Any, q0: np.ndarray, qpos: np.ndarray) -> float:
    P = model.parameters()
    iy = list(P.coordinates).index(P.base_coordinates[1])
    return float(q0[iy] - mv.qpos_to_q(qpos)[iy])


def mujoco_rest_depth(model: Any, q0: np.ndarray, load: float = 0.0, seconds: float = 4.0) -> tuple[float, float]:
    """(sinkage (m), largest |qvel| at the end) of the MuJoCo view's body settled from touching the ground."""
    import mujoco

    mv, m, d = _locked_mujoco(model, q0, load)
    d.qpos[:] = mv.q_to_qpos(q0)
    for _ in range(round(seconds / m.opt.timestep)):
        mujoco.mj_step(m, d)
    return _sinkage(model, mv, q0, d.qpos), float(np.max(np.abs(d.qvel)))


def mujoco_drop(model: Any, q0: np.ndarray, height: float, seconds: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """(time, total vertical GRF) of the MuJoCo view's body dropped from ``height`` above touching."""
    import mujoco

    mv, m, d = _locked_mujoco(model, q0, 0.0)
    q = q0.copy()
    q[list(model.parameters().coordinates).index(model.parameters().base_coordinates[1])] += height
    d.qpos[:] = mv.q_to_qpos(q)
    n = round(seconds / m.opt.timestep)
    t, f = np.zeros(n), np.zeros(n)
    for k in range(n):
        mujoco.mj_step(m, d)
        cf = mv.contact_forces(d)
        t[k], f[k] = d.time, cf["grf_r"][1] + cf["grf_l"][1]
    return t, f


def casadi_drop(model: Any, q0: np.ndarray, height: float, seconds: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """(time, total vertical GRF) of the CasADi view's body dropped from ``height``, integrated accurately."""
    from scipy.integrate import solve_ivp

    P = model.parameters()
    y0 = float(q0[list(P.coordinates).index(P.base_coordinates[1])])
    M, g = P.total_mass, P.gravity
    sol = solve_ivp(lambda _t, x: [x[1], _vertical_force(model, q0, x[0], x[1]) / M - g], (0.0, seconds),
                    [y0 + height, 0.0], max_step=2e-4, rtol=1e-8, atol=1e-10)
    return sol.t, np.array([_vertical_force(model, q0, y, vy) for y, vy in sol.y.T])


def compare_drops(model: Any, q0: np.ndarray, heights: tuple[float, ...], window: float = 0.25) -> list[dict[str, float]]:
    """Per drop height: each view's peak vertical GRF and least GRF after the peak (BW), and the RMS
    difference (BW) of the two curves over ``window`` s after touch-down (where each first exceeds 0.5 BW)."""
    W = model.parameters().total_mass * model.parameters().gravity
    out = []
    for h in heights:
        curves = []
        for drop in (casadi_drop, mujoco_drop):
            t, f = drop(model, q0, h, seconds=window + 0.15)
            t0 = t[int(np.argmax(f > 0.5 * W))]
            curves.append(np.interp(t0 + np.arange(0.0, window, 0.001), t, f) / W)
        c, m = curves
        out.append({"peak_casadi": float(c.max()), "peak_mujoco": float(m.max()),
                    "least_casadi": float(c[c.argmax():].min()), "least_mujoco": float(m[m.argmax():].min()),
                    "rms": float(np.sqrt(np.mean((c - m) ** 2)))})
    return out


def casadi_slip_speed(model: Any, q0: np.ndarray, push: float) -> float:
    """Slip speed (m/s) at which the CasADi view's friction on the standing body equals ``push`` body weights."""
    from scipy.optimize import brentq

    P = model.parameters()
    c = list(P.coordinates)
    q = q0.copy()
    q[c.index(P.base_coordinates[1])] -= casadi_rest_depth(model, q0)
    W = P.total_mass * P.gravity
    fn = model.casadi_view().functions["contact"]

    def friction(v: float) -> float:
        qd = np.zeros_like(q0)
        qd[c.index(P.base_coordinates[0])] = v
        return -float(np.sum(np.asarray(fn(q=q, qdot=qd)["f_sphere"])[0]))

    return brentq(lambda v: friction(v) - push * W, 1e-9, 5.0)


def mujoco_slip_speed(model: Any, q0: np.ndarray, push: float, seconds: float = 1.0) -> float:
    """Mean slip speed (m/s) of the MuJoCo view's standing body over the second half of ``seconds`` of a
    horizontal push of ``push`` body weights (after settling 1.5 s)."""
    import mujoco

    P = model.parameters()
    mv, m, d = _locked_mujoco(model, q0, 0.0)
    j = m.joint(P.base_coordinates[0]).id
    m.jnt_limited[j] = 0
    d.qpos[:] = mv.q_to_qpos(q0)
    for _ in range(round(1.5 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    ix = int(m.jnt_dofadr[j])
    n = round(seconds / m.opt.timestep)
    v = np.zeros(n)
    for k in range(n):
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[ix] = push * P.total_mass * P.gravity
        mujoco.mj_step(m, d)
        v[k] = d.qvel[ix]
    return float(np.mean(v[n // 2:]))
