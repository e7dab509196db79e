"""Compiled (Numba) muscle and passive forces of gait2d for forward simulation.

The CasADi view's ``forward_forces`` is the reference; this module is a
second, independent implementation of the same equations, written by hand
for the per-step hot path of MuJoCo forward simulation (a CasADi call costs
13-30 us there, this one about 1 us) and cross-checked against CasADi in
``tests/models/test_gait2d_compiled.py`` (agreement to 1e-9 relative).

What it computes from ``(q, qdot, a)``:

* musculotendon lengths ``l_MT(q)`` of the piecewise-straight paths (fixed
  points, moving patella points ``polyval(poly, q_knee)``, smooth conditional
  points blended with ``tanh`` switches) in the pelvis-fixed frame, and their
  gradient ``dl_MT/dq`` analytically: a point ``p`` on body ``b`` moves with
  every hinge ``j`` between the pelvis and ``b`` as ``dp/dq_j = perp(p - o_j)``
  (``o_j`` the joint centre, ``perp(v) = (-v_y, v_x)``), plus ``R(theta_b)
  dlocal/dq`` for moving points; the moment arms are ``R = -dl_MT/dq``;
* De Groote et al. (2016) rigid-tendon fibre forces with pennation and fibre
  damping (``muscles.py``), the passive joint torques of the parameter file
  and ``tau_applied = R^T F + tau_passive`` (what the MuJoCo view applies);
* the De Groote activation dynamics (explicit Euler step).

:class:`CompiledForces` packs the parameters into arrays once; its
``arrays`` tuple is what the ``@njit`` kernels take, so that a compiled
simulation loop can call :func:`forward_forces_kernel` directly.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:  # pragma: no cover
    from .parameters import Parameters

__all__ = ["CompiledForces", "ModelArrays", "forward_forces_kernel", "muscle_states_kernel", "activation_step_kernel"]

ModelArrays = namedtuple(
    "ModelArrays",
    [
        # bodies (pelvis-fixed tree, parents first)
        "body_parent", "body_coord", "body_jpos",
        # path points
        "pt_body", "pt_pos", "pt_coord", "pt_px", "pt_py",
        # muscles: main path [start, end), path without the conditional point, switch
        "path_start", "path_end", "alt_start", "alt_end",
        "cond_coord", "cond_lo", "cond_hi", "cond_use_lo", "cond_use_hi",
        # muscle constants
        "fmax", "lopt", "lts", "width", "vmax",
        # passive joint torques: has, k0..k3, theta (lower, upper), damping
        "pas_has", "pas_k", "pas_th", "pas_d",
        # scalars packed in one array: fiber damping, conditional smoothing, activation (tau_a, tau_d, b)
        "scalars",
        # work arrays (reused, not thread safe)
        "w_theta", "w_origin", "w_cs", "w_p", "w_dlen",
        # per-muscle state of the last call: vM (m/s), F_ce, F_pass (N), f_L
        "w_state",
    ],
)


class CompiledForces:
    """Array form of a :class:`~.parameters.Parameters` and NumPy-facing wrappers of the kernels.

    ``forward_forces(q, qdot, a)`` returns ``(tau_applied, F, lMtilde)`` in
    the model's coordinate / muscle order, like the CasADi view's
    ``forward_forces`` (plus the normalised fibre lengths).  Not thread safe:
    the work arrays are shared; build one per thread.
    """

    def __init__(self, params: Parameters) -> None:
        P = params
        names = [b.name for b in P.bodies]
        bidx = {n: i for i, n in enumerate(names)}
        nb, nq, nm = len(P.bodies), len(P.coordinates), len(P.muscles)
        parent = np.full(nb, -1, dtype=np.int64)
        coord = np.full(nb, -1, dtype=np.int64)
        jpos = np.zeros((nb, 2))
        for i, b in enumerate(P.bodies):
            if b.parent is not None:
                parent[i] = bidx[b.parent]
                if parent[i] >= i:
                    raise ValueError(f"body {b.name!r} listed before its parent {b.parent!r}")
                coord[i] = P.coordinate_index(b.coordinate)
                jpos[i] = b.joint_pos
        deg = max([len(p.poly_x) for m in P.muscles for p in m.path] + [len(p.poly_y) for m in P.muscles for p in m.path] + [1])
        pts_body, pts_pos, pts_coord, pts_px, pts_py = [], [], [], [], []

        def add_points(path: tuple) -> tuple[int, int]:
            start = len(pts_body)
            for p in path:
                pts_body.append(bidx[p.body])
                pts_pos.append(p.pos)
                if p.coordinate is None:
                    pts_coord.append(-1)
                    pts_px.append(np.zeros(deg))
                    pts_py.append(np.zeros(deg))
                else:
                    pts_coord.append(P.coordinate_index(p.coordinate))
                    pts_px.append(np.r_[np.zeros(deg - len(p.poly_x)), p.poly_x])  # leading zeros: same Horner value
                    pts_py.append(np.r_[np.zeros(deg - len(p.poly_y)), p.poly_y])
            return start, len(pts_body)

        path_start, path_end = np.zeros(nm, np.int64), np.zeros(nm, np.int64)
        alt_start, alt_end = np.zeros(nm, np.int64), np.zeros(nm, np.int64)
        cond_coord = np.full(nm, -1, dtype=np.int64)
        cond_lo, cond_hi = np.zeros(nm), np.zeros(nm)
        use_lo, use_hi = np.zeros(nm), np.zeros(nm)
        for i, m in enumerate(P.muscles):
            path_start[i], path_end[i] = add_points(m.path)
            if m.conditional is not None:
                alt_start[i], alt_end[i] = add_points(m.path_without_conditional())
                _, c, lo, hi = m.conditional
                cond_coord[i] = P.coordinate_index(c)
                cond_lo[i], cond_hi[i] = lo, hi
                r_lo, r_hi = P.ranges[c]
                use_lo[i], use_hi[i] = float(lo > r_lo), float(hi < r_hi)
        pas_has = np.zeros(nq)
        pas_k = np.zeros((nq, 4))
        pas_th = np.zeros((nq, 2))
        pas_d = np.zeros(nq)
        for i, c in enumerate(P.coordinates):
            spec = P.passive.get(c)
            if spec is not None:
                pas_has[i] = 1.0
                pas_k[i] = spec["k"]
                pas_th[i] = spec["theta"]
                pas_d[i] = spec["damping"]
        mm = P.muscle_model
        scalars = np.array(
            [
                mm["fiber_damping"],
                mm.get("conditional_smoothing", 10.0),
                mm["activation_time_constant"],
                mm["deactivation_time_constant"],
                mm["activation_smoothing"],
            ]
        )
        npt = len(pts_body)
        self.nq, self.nm = nq, nm
        self.arrays = ModelArrays(
            parent, coord, jpos,
            np.array(pts_body, np.int64), np.array(pts_pos, float).reshape(npt, 2), np.array(pts_coord, np.int64),
            np.array(pts_px, float).reshape(npt, deg), np.array(pts_py, float).reshape(npt, deg),
            path_start, path_end, alt_start, alt_end, cond_coord, cond_lo, cond_hi, use_lo, use_hi,
            np.array([m.max_isometric_force for m in P.muscles]),
            np.array([m.optimal_fiber_length for m in P.muscles]),
            np.array([m.tendon_slack_length for m in P.muscles]),
            np.array([m.optimal_fiber_length * math.sin(m.pennation_angle) for m in P.muscles]),
            np.array([m.max_contraction_velocity for m in P.muscles]),
            pas_has, pas_k, pas_th, pas_d, scalars,
            np.zeros(nb), np.zeros((nb, 2)), np.zeros((nb, 2)), np.zeros((npt, 4)), np.zeros((1, nq)),
            np.zeros((nm, 4)),
        )
        self._tau = np.zeros(nq)
        self._F = np.zeros(nm)
        self._lMt = np.zeros(nm)
        self._R = np.zeros((nm, nq))
        self._lMT = np.zeros(nm)

    def forward_forces(self, q: np.ndarray, qdot: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(tau_applied, F, lMtilde)`` (copies) for one state."""
        forward_forces_kernel(
            np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(qdot, dtype=float),
            np.ascontiguousarray(a, dtype=float), self.arrays, self._tau, self._F, self._lMt, self._lMT, self._R,
        )
        return self._tau.copy(), self._F.copy(), self._lMt.copy()

    def geometry(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(lMT, R)``: musculotendon lengths and moment arms ``R = -dlMT/dq`` (copies)."""
        nq = self.nq
        forward_forces_kernel(
            np.ascontiguousarray(q, dtype=float), np.zeros(nq), np.zeros(self.nm), self.arrays,
            self._tau, self._F, self._lMt, self._lMT, self._R,
        )
        return self._lMT.copy(), self._R.copy()

    def muscle_states(self, Q: np.ndarray, QD: np.ndarray, A: np.ndarray) -> dict[str, np.ndarray]:
        """``lMtilde, vM, F_ce, F_pass, f_L`` at n states (rows of Q, QD, A), each ``(nm, n)``."""
        Q, QD, A = (np.ascontiguousarray(x, dtype=float) for x in (Q, QD, A))
        out = np.zeros((Q.shape[0], 5, self.nm))
        muscle_states_kernel(Q, QD, A, self.arrays, out)
        return {name: np.ascontiguousarray(out[:, j, :].T) for j, name in enumerate(("lMtilde", "vM", "F_ce", "F_pass", "f_L"))}

    def activation_step(self, e: np.ndarray, a: np.ndarray, dt: float) -> np.ndarray:
        """``a + dt * adot(e, a)`` (explicit Euler on the De Groote dynamics)."""
        out = np.array(a, dtype=float)
        activation_step_kernel(np.ascontiguousarray(e, dtype=float), out, dt, self.arrays.scalars)
        return out


# ---------------------------------------------------------------- kernels
@njit(cache=True, inline="always", error_model="numpy")
def _horner(c: np.ndarray, x: float) -> tuple[float, float]:
    """Value and derivative of the polynomial with coefficients ``c`` (highest power first)."""
    v = c[0]
    dv = 0.0
    for k in range(1, c.shape[0]):
        dv = dv * x + v
        v = v * x + c[k]
    return v, dv


@njit(cache=True, inline="always", error_model="numpy")
def _path_length(
    start: int,
    end: int,
    q: np.ndarray,
    pt_body: np.ndarray,
    pt_coord: np.ndarray,
    pt_pos: np.ndarray,
    pt_px: np.ndarray,
    pt_py: np.ndarray,
    body_coord: np.ndarray,
    body_parent: np.ndarray,
    origin: np.ndarray,
    cs: np.ndarray,
    P: np.ndarray,
    out_dl: np.ndarray,
    row: int,
) -> float:
    """Length of the path made of points [start, end) and its gradient into ``out_dl[row]``.

    Reverse accumulation: ``dL/dp_k = u_(k-1) - u_k`` (unit vectors of the
    adjacent segments), then ``dL/dq_j = sum_k dL/dp_k . dp_k/dq_j``.  The
    arrays are passed one by one: field access on the big ``ModelArrays``
    tuple inside loops costs Numba about ten times more.
    """
    nq = q.shape[0]
    for k in range(start, end):
        b = pt_body[k]
        c, s = cs[b, 0], cs[b, 1]
        ci = pt_coord[k]
        if ci < 0:
            lx, ly = pt_pos[k, 0], pt_pos[k, 1]
        else:
            lx, dlx = _horner(pt_px[k], q[ci])
            ly, dly = _horner(pt_py[k], q[ci])
            P[k, 2] = c * dlx - s * dly  # d p / d q_ci from the moving point itself
            P[k, 3] = s * dlx + c * dly
        P[k, 0] = origin[b, 0] + c * lx - s * ly
        P[k, 1] = origin[b, 1] + s * lx + c * ly
    for j in range(nq):
        out_dl[row, j] = 0.0
    length = 0.0
    ux0 = uy0 = 0.0  # unit vector of the previous segment
    for k in range(start, end):
        if k < end - 1:
            dx, dy = P[k + 1, 0] - P[k, 0], P[k + 1, 1] - P[k, 1]
            seg = math.sqrt(dx * dx + dy * dy)
            length += seg
            ux, uy = dx / seg, dy / seg
        else:
            ux = uy = 0.0
        gx, gy = ux0 - ux, uy0 - uy  # dL / dp_k
        px, py = P[k, 0], P[k, 1]
        bb = pt_body[k]
        while body_coord[bb] >= 0:  # every hinge between the pelvis and the point's body
            out_dl[row, body_coord[bb]] += -gx * (py - origin[bb, 1]) + gy * (px - origin[bb, 0])
            bb = body_parent[bb]
        ci = pt_coord[k]
        if ci >= 0:
            out_dl[row, ci] += gx * P[k, 2] + gy * P[k, 3]
        ux0, uy0 = ux, uy
    return length


@njit(cache=True, error_model="numpy")
def forward_forces_kernel(
    q: np.ndarray,
    qdot: np.ndarray,
    a: np.ndarray,
    M: tuple,
    tau: np.ndarray,
    F: np.ndarray,
    lMtilde: np.ndarray,
    lMT: np.ndarray,
    R: np.ndarray,
) -> None:
    """Muscle + passive torques ``tau`` (nq), forces ``F``, ``lMtilde``, ``lMT`` and ``R`` (nm x nq) in place."""
    nq, nm = q.shape[0], a.shape[0]
    theta, origin, cs, P, dlen = M.w_theta, M.w_origin, M.w_cs, M.w_p, M.w_dlen
    body_parent, body_coord, body_jpos = M.body_parent, M.body_coord, M.body_jpos
    pt_body, pt_coord, pt_pos, pt_px, pt_py = M.pt_body, M.pt_coord, M.pt_pos, M.pt_px, M.pt_py
    path_start, path_end, alt_start, alt_end = M.path_start, M.path_end, M.alt_start, M.alt_end
    cond_coord, cond_lo, cond_hi, cond_use_lo, cond_use_hi = M.cond_coord, M.cond_lo, M.cond_hi, M.cond_use_lo, M.cond_use_hi
    fmax, lopt_, lts, width, vmax = M.fmax, M.lopt, M.lts, M.width, M.vmax
    pas_has, pas_k, pas_th, pas_d = M.pas_has, M.pas_k, M.pas_th, M.pas_d
    state = M.w_state
    # pelvis-fixed kinematics
    for b in range(theta.shape[0]):  # parents first
        p = body_parent[b]
        if p < 0:
            theta[b] = 0.0
            origin[b, 0] = 0.0
            origin[b, 1] = 0.0
            continue
        tp = theta[p]
        c, s = math.cos(tp), math.sin(tp)
        jx, jy = body_jpos[b, 0], body_jpos[b, 1]
        origin[b, 0] = origin[p, 0] + c * jx - s * jy
        origin[b, 1] = origin[p, 1] + s * jx + c * jy
        theta[b] = tp + q[body_coord[b]]
    for b in range(theta.shape[0]):
        cs[b, 0] = math.cos(theta[b])
        cs[b, 1] = math.sin(theta[b])
    fdamp, kc = M.scalars[0], M.scalars[1]
    for j in range(nq):
        tau[j] = 0.0
    for i in range(nm):
        L = _path_length(
            path_start[i], path_end[i], q, pt_body, pt_coord, pt_pos, pt_px, pt_py, body_coord, body_parent, origin, cs, P, R, i
        )
        ci = cond_coord[i]
        if ci >= 0:
            L2 = _path_length(
                alt_start[i], alt_end[i], q, pt_body, pt_coord, pt_pos, pt_px, pt_py, body_coord, body_parent, origin, cs, P, dlen, 0
            )
            qc = q[ci]
            w, dw = 1.0, 0.0
            if cond_use_lo[i] > 0.0:
                t = math.tanh(kc * (qc - cond_lo[i]))
                f, df = 0.5 + 0.5 * t, 0.5 * kc * (1.0 - t * t)
                dw = dw * f + w * df
                w = w * f
            if cond_use_hi[i] > 0.0:
                t = math.tanh(kc * (cond_hi[i] - qc))
                f, df = 0.5 + 0.5 * t, -0.5 * kc * (1.0 - t * t)
                dw = dw * f + w * df
                w = w * f
            for j in range(nq):
                R[i, j] = w * R[i, j] + (1.0 - w) * dlen[0, j]
            R[i, ci] += (L - L2) * dw
            L = w * L + (1.0 - w) * L2
        lMT[i] = L
        vMT = 0.0
        for j in range(nq):
            vMT += R[i, j] * qdot[j]  # R holds dlMT/dq here
            R[i, j] = -R[i, j]
        lopt = lopt_[i]
        dl = L - lts[i]
        lM = math.sqrt(dl * dl + width[i] ** 2)
        cos_a = dl / lM
        lt = lM / lopt
        lMtilde[i] = lt
        vt = vMT * cos_a / (vmax[i] * lopt)
        fL = (
            0.815 * math.exp(-0.5 * (lt - 1.055) ** 2 / (0.162 + 0.063 * lt) ** 2)
            + 0.433 * math.exp(-0.5 * (lt - 0.717) ** 2 / (-0.030 + 0.200 * lt) ** 2)
            + 0.100 * math.exp(-0.5 * (lt - 1.000) ** 2 / (0.354 + 0.000 * lt) ** 2)
        )
        x = -8.149 * vt - 0.374
        fV = -0.318 * math.log(x + math.sqrt(x * x + 1.0)) + 0.886
        fPE = (math.exp(4.0 * (lt - 1.0) / 0.6) - 1.0) / (math.exp(4.0) - 1.0)
        fm = fmax[i]
        Fi = fm * (a[i] * fL * fV + fPE + fdamp * vt) * cos_a
        F[i] = Fi
        state[i, 0] = vt * vmax[i] * lopt
        state[i, 1] = fm * a[i] * fL * fV
        state[i, 2] = fm * fPE
        state[i, 3] = fL
        for j in range(nq):
            tau[j] += R[i, j] * Fi
    for j in range(nq):
        if pas_has[j] > 0.0:
            k = pas_k[j]
            tau[j] += (
                k[0] * math.exp(k[1] * (q[j] - pas_th[j, 1]))
                + k[2] * math.exp(k[3] * (q[j] - pas_th[j, 0]))
                - pas_d[j] * qdot[j]
            )


@njit(cache=True, error_model="numpy")
def muscle_states_kernel(Q: np.ndarray, QD: np.ndarray, A: np.ndarray, M: tuple, out: np.ndarray) -> None:
    """Per node k: ``out[k] = [lMtilde, vM, F_ce, F_pass, f_L]`` (5 x nm) from ``(Q[k], QD[k], A[k])``."""
    nq, nm = Q.shape[1], A.shape[1]
    tau, F, lMt, lMT, R = np.zeros(nq), np.zeros(nm), np.zeros(nm), np.zeros(nm), np.zeros((nm, nq))
    ws = M.w_state
    q, qd, a = np.zeros(nq), np.zeros(nq), np.zeros(nm)
    for k in range(Q.shape[0]):
        q[:] = Q[k]
        qd[:] = QD[k]
        a[:] = A[k]
        forward_forces_kernel(q, qd, a, M, tau, F, lMt, lMT, R)
        for i in range(nm):
            out[k, 0, i] = lMt[i]
            for j in range(4):
                out[k, j + 1, i] = ws[i, j]


@njit(cache=True, error_model="numpy")
def activation_step_kernel(e: np.ndarray, a: np.ndarray, dt: float, scalars: np.ndarray) -> None:
    """``a <- a + dt * adot(e, a)``, De Groote 2016 smooth activation dynamics, in place."""
    tau_a, tau_d, b = scalars[2], scalars[3], scalars[4]
    for i in range(a.shape[0]):
        d = e[i] - a[i]
        f = 0.5 + 0.5 * math.tanh(b * d)
        s = 0.5 + 1.5 * a[i]
        a[i] += dt * (f / (tau_a * s) + (1.0 - f) * s / tau_d) * d

