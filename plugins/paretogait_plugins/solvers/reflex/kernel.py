"""The compiled (Numba) forward-simulation loop: MuJoCo + muscles + reflex controller.

One call of :func:`run_kernel` runs the whole simulation without returning to
Python: per time step it calls MuJoCo's ``mj_step1`` (kinematics, collision
and position/velocity sensors at ``t_k``), computes the muscle and passive
forces (:mod:`paretogait_plugins.models.gait2d.compiled`), runs the
controller (:func:`controller_step`, the same laws and tables as the NumPy
:class:`~.controller.ReflexController`, which stays the readable reference
and is cross-checked against this one in the tests), writes
``qfrc_applied`` and the torque-actuator controls, calls ``mj_step2``
(actuation, constraint solve, integration), advances the muscle activations
(explicit Euler) and checks for a fall or a non-finite state.

MuJoCo is called through its C API (``libmujoco`` shipped in the ``mujoco``
wheel, the library the Python bindings themselves load) with the addresses of
the bindings' ``MjModel``/``MjData``; the arrays the kernel reads
(``qpos``, ``qvel``, ``sensordata``...) are the bindings' zero-copy views of
the same memory.  Split stepping (``mj_step1``/``mj_step2``) is valid for
the Euler integrator the model uses.

Sensed contact: each foot's net contact force (the model's MuJoCo contact
sensors) is that of the previous step's constraint solve (one step, 1-2 ms,
late; small against the 5-20 ms neural delays).  Muscle forces, fibre
lengths, joint angles and the ankle/centre-of-mass positions are those at
``t_k``.
"""

from __future__ import annotations

import math
import os
from collections import namedtuple

import numpy as np
from numba import njit, types

from paretogait_plugins.models.gait2d.compiled import activation_step_kernel, forward_forces_kernel

__all__ = ["ControllerArrays", "controller_arrays", "controller_step", "run_kernel", "STATUS_CODES"]


def _load_mujoco() -> None:
    import llvmlite.binding as llb
    import mujoco

    folder = os.path.dirname(mujoco.__file__)
    libs = sorted(f for f in os.listdir(folder) if f.startswith("libmujoco.") and (".so" in f or f.endswith(".dylib")))
    if not libs:
        raise ImportError(f"no libmujoco shared library in {folder}")
    llb.load_library_permanently(os.path.join(folder, libs[-1]))


_load_mujoco()
_mj_step1 = types.ExternalFunction("mj_step1", types.void(types.voidptr, types.voidptr))
_mj_step2 = types.ExternalFunction("mj_step2", types.void(types.voidptr, types.voidptr))

#: Kernel return codes -> SimulationResult.status.
STATUS_CODES = ("completed", "fall_pelvis_height", "fall_trunk_angle", "numerical_nan")

ControllerArrays = namedtuple(
    "ControllerArrays",
    [
        "W", "cols", "delay", "inv_fmax", "Mq", "leg",
        "t_coord", "t_leg", "t_kp", "t_kd", "t_target",
        # e_min, contact threshold (N), d_late_stance, d_late_swing (m), target speed (m/s),
        # pelvis_tx index in q
        "scalars",
        # state: ring buffer (nbuf x nsens), FSM state per leg, step counter [k]
        "buf", "fsm", "counter",
    ],
)


def controller_arrays(ctrl) -> ControllerArrays:  # noqa: ANN001 - ReflexController
    """The tables of a :class:`~.controller.ReflexController` (its current parameters) for the kernel."""
    na = ctrl.na
    buf = np.zeros((ctrl.nbuf, ctrl.nsens))
    buf[:, -1] = 1.0
    return ControllerArrays(
        np.ascontiguousarray(ctrl._W),
        np.ascontiguousarray(ctrl._cols, dtype=np.int64),
        np.ascontiguousarray(ctrl.delay_steps, dtype=np.int64),
        np.ascontiguousarray(ctrl._inv_fmax),
        np.ascontiguousarray(ctrl._Mq),
        np.ascontiguousarray(ctrl.leg, dtype=np.int64),
        np.ascontiguousarray(ctrl._t_coord, dtype=np.int64).reshape(na),
        np.ascontiguousarray(ctrl._t_leg, dtype=np.int64).reshape(na),
        np.ascontiguousarray(ctrl._t_kp).reshape(na),
        np.ascontiguousarray(ctrl._t_kd).reshape(na),
        np.ascontiguousarray(ctrl._t_target).reshape(na, 2),
        np.array([ctrl.e_min, ctrl.contact_threshold, ctrl.d_late_stance, ctrl.d_late_swing,
                  ctrl.target_speed, float(ctrl._i_tx)]),
        buf,
        np.zeros(2, dtype=np.int64),
        np.zeros(1, dtype=np.int64),
    )


@njit(cache=True, inline="always", error_model="numpy")
def _fsm(s: int, contact: bool, d: float, d_ls: float, d_lsw: float) -> int:
    if s < 2:
        if not contact:
            return 2
        return 1 if (s == 0 and d < d_ls) else s
    if contact:
        return 0
    return 3 if (s == 2 and d > d_lsw) else s


@njit(cache=True, error_model="numpy")
def controller_step(
    F: np.ndarray,
    lMt: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    grf_y: np.ndarray,
    dx: np.ndarray,
    C: tuple,
    e: np.ndarray,
    et: np.ndarray,
) -> None:
    """One control step into ``e``/``et`` (the twin of ``ReflexController.update``)."""
    nm = F.shape[0]
    buf, inv_fmax = C.buf, C.inv_fmax
    nbuf = buf.shape[0]
    k = C.counter[0]
    r = k % nbuf
    for i in range(nm):
        buf[r, i] = F[i] * inv_fmax[i]
        buf[r, nm + i] = lMt[i]
    o_q, o_qd = 2 * nm, 2 * nm + 5
    Mq = C.Mq
    for s in range(5):
        vq = 0.0
        vd = 0.0
        for j in range(q.shape[0]):
            vq += Mq[s, j] * q[j]
            vd += Mq[s, j] * qd[j]
        buf[r, o_q + s] = vq
        buf[r, o_qd + s] = vd
    o_d = 2 * nm + 10
    buf[r, o_d] = dx[0]
    buf[r, o_d + 1] = dx[1]
    buf[r, o_d + 2] = qd[int(C.scalars[5])] - C.scalars[4]
    e_min, th, d_ls, d_lsw = C.scalars[0], C.scalars[1], C.scalars[2], C.scalars[3]
    fsm = C.fsm
    for leg in range(2):
        contact = grf_y[leg] > th
        if k == 0:
            if contact:
                fsm[leg] = 1 if dx[leg] < d_ls else 0
            else:
                fsm[leg] = 3 if dx[leg] > d_lsw else 2
        else:
            fsm[leg] = _fsm(fsm[leg], contact, dx[leg], d_ls, d_lsw)
    if k == 0:
        for rr in range(nbuf):  # constant history before t_0
            if rr != r:
                for c in range(buf.shape[1]):
                    buf[rr, c] = buf[r, c]
    W, cols, legs, delay = C.W, C.cols, C.leg, C.delay
    ns = W.shape[3]
    for i in range(nm):
        st = fsm[legs[i]]
        row = (k - delay[i]) % nbuf
        total = 0.0
        for grp in range(4):
            u = 0.0
            for j in range(ns):
                u += W[i, st, grp, j] * buf[row, cols[i, j]]
            if grp < 3 and u < 0.0:
                u = 0.0
            total += u
        if total < e_min:
            total = e_min
        elif total > 1.0:
            total = 1.0
        e[i] = total
    t_coord, t_leg, t_kp, t_kd, t_target = C.t_coord, C.t_leg, C.t_kp, C.t_kd, C.t_target
    for t in range(et.shape[0]):
        c = t_coord[t]
        lg = t_leg[t]
        col = 0
        if lg >= 0 and fsm[lg] >= 2:
            col = 1
        v = t_kp[t] * (t_target[t, col] - q[c]) - t_kd[t] * qd[c]
        et[t] = -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
    C.counter[0] = k + 1


@njit(cache=True, error_model="numpy")
def run_kernel(
    mp: int,
    dp: int,
    n: int,
    dt: float,
    qpos: np.ndarray,
    qvel: np.ndarray,
    qfrc: np.ndarray,
    ctrl: np.ndarray,
    act: np.ndarray,
    sensordata: np.ndarray,
    xpos: np.ndarray,
    subtree_com: np.ndarray,
    idx: np.ndarray,
    a: np.ndarray,
    M: tuple,
    C: tuple,
    limits: np.ndarray,
    Q: np.ndarray,
    QD: np.ndarray,
    A: np.ndarray,
    E: np.ndarray,
    FF: np.ndarray,
    AT: np.ndarray,
    ET: np.ndarray,
    GRF: np.ndarray,
    ST: np.ndarray,
) -> tuple[int, int]:
    """Simulate ``n`` steps; returns ``(status code, steps completed)`` (see :data:`STATUS_CODES`).

    ``idx`` (int64, 3 x nq + 8): qpos address, qvel address of each of our
    coordinates, then [pelvis_tx, pelvis_ty, pelvis_tilt, lumbar] indices in
    our order (4), foot body ids (2), root body id, sensor address of the
    right foot (the left follows it by 3); the rest unused.  ``limits``:
    [min pelvis height, max |trunk angle|].  Output rows hold the state at
    ``t_k`` and the excitations applied over ``[t_k, t_k+1)``.
    """
    nq = Q.shape[1]
    nm = a.shape[0]
    na = ET.shape[1]
    q = np.zeros(nq)
    qd = np.zeros(nq)
    tau = np.zeros(nq)
    F = np.zeros(nm)
    lMt = np.zeros(nm)
    lMT = np.zeros(nm)
    R = np.zeros((nm, nq))
    e = np.zeros(nm)
    et = np.zeros(na)
    grf_y = np.zeros(2)
    dx = np.zeros(2)
    i_ty, i_tilt, i_lum = idx[2 * nq + 1], idx[2 * nq + 2], idx[2 * nq + 3]
    foot_r, foot_l, root, s_adr = idx[2 * nq + 4], idx[2 * nq + 5], idx[2 * nq + 6], idx[2 * nq + 7]
    h_min, trunk_max = limits[0], limits[1]
    for k in range(n):
        _mj_step1(mp, dp)
        for j in range(nq):
            q[j] = qpos[idx[j]]
            qd[j] = qvel[idx[nq + j]]
        forward_forces_kernel(q, qd, a, M, tau, F, lMt, lMT, R)
        # sensor: -(net force on the foot), world frame (x, y, z); our y is MuJoCo's z
        GRF[k, 0, 0] = -sensordata[s_adr]
        GRF[k, 0, 1] = -sensordata[s_adr + 2]
        GRF[k, 1, 0] = -sensordata[s_adr + 3]
        GRF[k, 1, 1] = -sensordata[s_adr + 5]
        grf_y[0] = GRF[k, 0, 1]
        grf_y[1] = GRF[k, 1, 1]
        dx[0] = xpos[foot_r, 0] - subtree_com[root, 0]
        dx[1] = xpos[foot_l, 0] - subtree_com[root, 0]
        controller_step(F, lMt, q, qd, grf_y, dx, C, e, et)
        for j in range(nq):
            Q[k, j] = q[j]
            QD[k, j] = qd[j]
            qfrc[idx[nq + j]] = tau[j]
        for i in range(nm):
            A[k, i] = a[i]
            E[k, i] = e[i]
            FF[k, i] = F[i]
        for t in range(na):
            AT[k, t] = act[t]
            ET[k, t] = et[t]
            ctrl[t] = et[t]
        ST[k, 0] = C.fsm[0]
        ST[k, 1] = C.fsm[1]
        _mj_step2(mp, dp)
        activation_step_kernel(e, a, dt, M.scalars)
        total = 0.0
        for j in range(qpos.shape[0]):
            total += qpos[j]
        for j in range(qvel.shape[0]):
            total += qvel[j]
        for i in range(nm):
            total += a[i]
        if not math.isfinite(total):
            return 3, k + 1
        if qpos[idx[i_ty]] < h_min:
            return 1, k + 1
        if abs(qpos[idx[i_tilt]] + qpos[idx[i_lum]]) > trunk_max:
            return 2, k + 1
    return 0, n
