"""The compiled (Numba) forward-simulation loop: MuJoCo + the model's forces + the reflex controller.

One call of :func:`run_kernel` runs the whole simulation without returning to
Python: per time step it calls MuJoCo's ``mj_step1`` (kinematics, collision
and position/velocity sensors at ``t_k``), the model's compiled force step
(``forces(q, qdot, a) -> (tau_applied, F, lMtilde)``: the CasADi view's own
functions generated as C, see :mod:`paretogait.codegen`), the reflex
controller (:func:`controller_step`, the only implementation of the control
law), writes ``qfrc_applied`` and the torque-actuator controls, calls
``mj_step2`` (actuation, constraint solve, integration), advances the muscle
activations with the model's compiled ``activation(e, a) -> adot`` (explicit
Euler) and then the model's extra muscle states with its compiled
``muscle_state(q, qdot, a, s, dt) -> sdot`` (``s += dt sdot``) at the
posture and activations of ``t_k+1`` and the states ``s`` of ``t_k``: a
stiff state (compliant tendons) then tracks the posture it ends the step in,
which halves its error against a 20 us reference at 2 ms (median 0.011
against 0.029 F_max, open loop over a walking run) at no cost; a model
without such states has ``s`` of size 0 and the call is skipped.  It then
checks for a fall or a non-finite state.

MuJoCo is called through its C API (``libmujoco`` shipped in the ``mujoco``
wheel, the library the Python bindings themselves load) with the addresses of
the bindings' ``MjModel``/``MjData``; the arrays the kernel reads
(``qpos``, ``qvel``, ``sensordata``...) are the bindings' zero-copy views of
the same memory.  Split stepping (``mj_step1``/``mj_step2``) is valid for
the Euler integrator the model uses.  Every C function (MuJoCo's and the
model's) is called by address (:func:`paretogait.codegen.call_ptr2`), so the
kernel is compiled once for every model and cached by Numba.

Debugging: with ``NUMBA_DISABLE_JIT=1`` the same code runs as plain Python
(the C calls go through ctypes), slowly but step by step.

Sensed contact: each foot's net contact force (the model's MuJoCo contact
sensors) is that of the previous step's constraint solve (one step, 1-2 ms,
late; small against the 5-20 ms neural delays).  Muscle forces, fibre
lengths, joint angles and the ankle/centre-of-mass positions are those at
``t_k``.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from paretogait.codegen import call_flat, call_ptr2, symbol_address

if TYPE_CHECKING:  # pragma: no cover
    from .controller import ReflexController

__all__ = ["MJ_STEP", "STATUS_CODES", "ControllerStepper", "controller_step", "fsm_transition", "run_kernel"]


def _mujoco_library() -> str:
    import mujoco

    folder = os.path.dirname(mujoco.__file__)
    libs = sorted(f for f in os.listdir(folder) if f.startswith("libmujoco.") and (".so" in f or f.endswith(".dylib")))
    if not libs:
        raise ImportError(f"no libmujoco shared library in {folder}")
    return os.path.join(folder, libs[-1])


#: Addresses of MuJoCo's ``mj_step1`` and ``mj_step2`` (the library the bindings load).
MJ_STEP = np.array([symbol_address(_mujoco_library(), f) for f in ("mj_step1", "mj_step2")], dtype=np.int64)

#: Kernel return codes -> SimulationResult.status.
STATUS_CODES = ("completed", "fall_pelvis_height", "fall_trunk_angle", "numerical_nan")


@njit(cache=True, inline="always", error_model="numpy")
def fsm_transition(s: int, contact: bool, d: float, d_ls: float, d_lsw: float) -> int:
    """Next FSM state of one limb (0-3, see :mod:`.controller`): ``contact`` from the vertical GRF,
    ``d = x_ankle - x_com`` (m); ``d_ls``/``d_lsw``: the early->late stance / swing thresholds."""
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
    """One control step: sensors at ``t_k`` -> excitations ``e`` (muscles), ``et`` (torque actuators), in place.

    ``F`` muscle forces (N), ``lMt`` normalised fibre lengths, ``q``/``qd`` in
    the controller's coordinate order, ``grf_y`` vertical GRF per leg [r, l]
    (N), ``dx`` = x_ankle - x_com per leg [r, l] (m); ``C`` the
    :class:`~.controller.ControllerArrays` of :meth:`~.controller.ReflexController.kernel_arrays`
    (its ``buf``, ``fsm`` and ``counter`` are the controller state, updated here).

    Sensors enter a ring buffer row (``~F``, ``~l``, trunk/hip/knee angles and
    rates, ``d`` per leg, ``v - v_target``, 1); each muscle reads the row of
    its neural delay; its four affine groups ``u_g = W[i, state, g] . sensors``
    (stretch, torso PD, hip PD rectified, the linear terms not; the non-zero
    weights only) are summed and clipped to ``[e_min, 1]``.  At the first step the FSM starts from the
    contact and ``d`` alone and the history is the current row.
    """
    nm = F.shape[0]
    buf, inv_fmax = C.buf, C.inv_fmax
    nbuf = buf.shape[0]
    k = C.counter[0]
    r = k % nbuf
    for i in range(nm):
        buf[r, i] = F[i] * inv_fmax[i]
        buf[r, nm + i] = lMt[i]
    o_q, o_qd = 2 * nm, 2 * nm + 5
    m_ptr, m_col, m_val = C.m_ptr, C.m_col, C.m_val
    for s in range(5):
        vq = 0.0
        vd = 0.0
        for p in range(m_ptr[s], m_ptr[s + 1]):
            vq += m_val[p] * q[m_col[p]]
            vd += m_val[p] * qd[m_col[p]]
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
            fsm[leg] = fsm_transition(fsm[leg], contact, dx[leg], d_ls, d_lsw)
    if k == 0:
        for rr in range(nbuf):  # constant history before t_0
            if rr != r:
                for c in range(buf.shape[1]):
                    buf[rr, c] = buf[r, c]
    w_ptr, w_col, w_val, legs, delay = C.w_ptr, C.w_col, C.w_val, C.leg, C.delay
    for i in range(nm):
        st = fsm[legs[i]]
        row = r - delay[i]  # (k - delay) mod nbuf
        if row < 0:
            row += nbuf
        b = (i * 4 + st) * 4
        total = 0.0
        for grp in range(4):
            u = 0.0
            for p in range(w_ptr[b + grp], w_ptr[b + grp + 1]):
                u += w_val[p] * buf[row, w_col[p]]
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
        et[t] = -1.0 if v < -1.0 else (min(v, 1.0))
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
    s: np.ndarray,
    fns: np.ndarray,
    lay: np.ndarray,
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
    S: np.ndarray,
    SD: np.ndarray,
) -> tuple[int, int]:
    """Simulate ``n`` steps; returns ``(status code, steps completed)`` (see :data:`STATUS_CODES`).

    ``mp``/``dp``: addresses of MuJoCo's ``mjModel``/``mjData``.  ``idx``
    (int64, 2 nq + 8): qpos address, qvel address of each of the model's
    coordinates, then [forward translation, vertical translation,
    orientation, trunk joint] indices in the model's order (4), foot body ids
    (2), root body id, sensor address of the right foot's contact force (the
    left follows it by 3).  ``a``, ``s``: the muscle activations and extra
    muscle states (updated in place).  ``fns`` (int64): addresses of ``mj_step1``,
    ``mj_step2``, the model's compiled ``forces``, ``activation`` and
    ``muscle_state`` functions (flat convention, :mod:`paretogait.codegen`); ``lay`` (int64):
    sizes and offsets of their flat arrays: forces [n_in, n_out, q, qdot, a,
    tau_applied, F, lMtilde, s], activation [n_in, n_out, e, a, adot],
    muscle_state [n_in, n_out, q, qdot, a, s, dt, sdot].
    ``limits``: [min pelvis height, max |trunk angle|].  Output rows hold
    the state at ``t_k`` (``S``: the muscle states; ``SD``: the rate of their
    step to ``t_k+1``) and the excitations applied over ``[t_k, t_k+1)``.
    """
    nq = Q.shape[1]
    nm = a.shape[0]
    ns = s.shape[0]
    na = ET.shape[1]
    f_step1, f_step2, f_forces, f_act, f_state = fns[0], fns[1], fns[2], fns[3], fns[4]
    xf, yf = np.zeros(lay[0]), np.zeros(lay[1])
    o_q, o_qd, o_a, o_tau, o_F, o_l, o_s = lay[2], lay[3], lay[4], lay[5], lay[6], lay[7], lay[8]
    xa, ya = np.zeros(lay[9]), np.zeros(lay[10])
    o_ae, o_aa, o_adot = lay[11], lay[12], lay[13]
    xs, ys = np.zeros(lay[14]), np.zeros(lay[15])
    os_q, os_qd, os_a, os_s, os_dt, os_sdot = lay[16], lay[17], lay[18], lay[19], lay[20], lay[21]
    xs[os_dt] = dt
    q = xf[o_q : o_q + nq]  # views: the force step reads q, qdot, a where the controller reads q, qdot
    qd = xf[o_qd : o_qd + nq]
    F = yf[o_F : o_F + nm]
    lMt = yf[o_l : o_l + nm]
    e = xa[o_ae : o_ae + nm]
    et = np.zeros(na)
    grf_y = np.zeros(2)
    dx = np.zeros(2)
    i_ty, i_tilt, i_lum = idx[2 * nq + 1], idx[2 * nq + 2], idx[2 * nq + 3]
    foot_a, foot_b, root, s_adr = idx[2 * nq + 4], idx[2 * nq + 5], idx[2 * nq + 6], idx[2 * nq + 7]
    h_min, trunk_max = limits[0], limits[1]
    for k in range(n):
        call_ptr2(f_step1, mp, dp)
        for j in range(nq):
            q[j] = qpos[idx[j]]
            qd[j] = qvel[idx[nq + j]]
        for i in range(nm):
            xf[o_a + i] = a[i]
        for i in range(ns):
            xf[o_s + i] = s[i]
        call_flat(f_forces, xf, yf)
        # sensor: -(net force on the foot), world frame (x, y, z); our y is MuJoCo's z
        GRF[k, 0, 0] = -sensordata[s_adr]
        GRF[k, 0, 1] = -sensordata[s_adr + 2]
        GRF[k, 1, 0] = -sensordata[s_adr + 3]
        GRF[k, 1, 1] = -sensordata[s_adr + 5]
        grf_y[0] = GRF[k, 0, 1]
        grf_y[1] = GRF[k, 1, 1]
        dx[0] = xpos[foot_a, 0] - subtree_com[root, 0]
        dx[1] = xpos[foot_b, 0] - subtree_com[root, 0]
        controller_step(F, lMt, q, qd, grf_y, dx, C, e, et)
        for j in range(nq):
            Q[k, j] = q[j]
            QD[k, j] = qd[j]
            qfrc[idx[nq + j]] = yf[o_tau + j]
        for i in range(nm):
            A[k, i] = a[i]
            E[k, i] = e[i]
            FF[k, i] = F[i]
        for i in range(ns):
            S[k, i] = s[i]
        for t in range(na):
            AT[k, t] = act[t]
            ET[k, t] = et[t]
            ctrl[t] = et[t]
        ST[k, 0] = C.fsm[0]
        ST[k, 1] = C.fsm[1]
        call_ptr2(f_step2, mp, dp)
        for i in range(nm):
            xa[o_aa + i] = a[i]
        call_flat(f_act, xa, ya)
        for i in range(nm):
            a[i] += dt * ya[o_adot + i]
        if ns > 0:  # the muscle states' step, at the posture and activations of t_k+1 (see above)
            for j in range(nq):
                xs[os_q + j] = qpos[idx[j]]
                xs[os_qd + j] = qvel[idx[nq + j]]
            for i in range(nm):
                xs[os_a + i] = a[i]
            for i in range(ns):
                xs[os_s + i] = s[i]
            call_flat(f_state, xs, ys)
            for i in range(ns):
                SD[k, i] = ys[os_sdot + i]
                s[i] += dt * ys[os_sdot + i]
        total = 0.0
        for j in range(qpos.shape[0]):
            total += qpos[j]
        for j in range(qvel.shape[0]):
            total += qvel[j]
        for i in range(nm):
            total += a[i]
        for i in range(ns):
            total += s[i]
        if not math.isfinite(total):
            return 3, k + 1
        if qpos[idx[i_ty]] < h_min:
            return 1, k + 1
        if abs(qpos[idx[i_tilt]] + qpos[idx[i_lum]]) > trunk_max:
            return 2, k + 1
    return 0, n


class ControllerStepper:
    """Steps :func:`controller_step` from Python on given sensor values (tests, debugging).

    ``controller``: a :class:`~.controller.ReflexController` (its current
    parameters); :meth:`update` takes the sensors of one step and returns
    ``(e, e_torque)`` (views of preallocated arrays: copy them to keep them).
    """

    def __init__(self, controller: ReflexController) -> None:
        self.arrays = controller.kernel_arrays()
        self.e = np.zeros(len(self.arrays.inv_fmax))
        self.e_torque = np.zeros(len(self.arrays.t_kp))

    def update(self, F: np.ndarray, lMtilde: np.ndarray, q: np.ndarray, qdot: np.ndarray, grf_y: np.ndarray,
               d_ankle_com: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f = [np.ascontiguousarray(v, dtype=float) for v in (F, lMtilde, q, qdot, grf_y, d_ankle_com)]
        controller_step(*f, self.arrays, self.e, self.e_torque)
        return self.e, self.e_torque

    @property
    def state(self) -> np.ndarray:
        """FSM state per leg [r, l] (0-3)."""
        return self.arrays.fsm.copy()

    @property
    def state_names(self) -> list[str]:
        from .controller import STATES

        return [STATES[s] for s in self.arrays.fsm]
