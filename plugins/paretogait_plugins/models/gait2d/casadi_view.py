"""The CasADi view of gait2d: every model equation as a named ``casadi.Function``.

Built once per :class:`~paretogait_plugins.models.gait2d.Gait2D` instance
(``model.casadi_view()``), from SX expressions.  Every Function takes column
vectors and evaluates on numbers (NumPy/DM) and symbols (SX/MX) alike; use
``f.map(N)`` (or ``f.map(N, "thread", k)``) to evaluate on N collocation
points at once.  Vector layouts (nq = 12, nm = 18, na = 3, ns = 4):

* ``q``, ``qdot``, ``qddot``, every torque vector: ``model.coordinate_names()``
* ``a``, ``e``, ``F``, ``edot``...: ``model.muscle_names()``
* ``a_torque``, ``e_torque``: ``model.torque_actuator_names()``
* contact spheres: ``view.sphere_names`` (heel_r, ball_r, heel_l, ball_l);
  ``f_sphere`` is 2 x ns, column k = [Fx forward, Fy vertical] on sphere k.

Implicit skeleton dynamics for collocation (Falisse et al. 2019): take
``qddot`` as a control and impose ``dynamics_residual(q, qdot, qddot, a,
a_torque, s) == 0`` at every collocation point (nq equations, including the
three pelvis coordinates, which have no actuator: no residual forces).
With ``adot = activation_dynamics(e, a)`` and ``a_torque_dot =
torque_activation_dynamics(e_torque, a_torque)`` the state is
``(q, qdot, a, a_torque, s)`` and the controls ``(qddot, e, e_torque,
sdot)``; with compliant tendons also ``muscle_state_residual(q, qdot, a, s,
sdot) == 0`` (De Groote 2016's implicit tendon dynamics).

Functions (inputs -> outputs):

``kinematics(q) -> (com[2], clearance[ns], sphere_pos[2 x ns], body_origin[2 x nb], body_angle[nb])``
    ``clearance``: height of each sphere's lowest point above the ground.
``inverse_dynamics(q, qdot, qddot, f_sphere) -> (tau_id[nq])``
    generalized forces needed for the motion given external sphere forces
    (applied at the contact points); ``f_sphere = 0`` gives the skeleton's
    inverse dynamics, equal to MuJoCo's ``qfrc_inverse``.
``mass_matrix(q) -> (M[nq x nq])``, ``bias_forces(q, qdot) -> (bias[nq])``
    ``tau_id = M qddot + bias`` when ``f_sphere = 0``.
``muscle_geometry(q) -> (lMT[nm], R[nm x nq])``: ``R = -d lMT / dq``.
``muscle_forces(q, qdot, a, s, sdot) -> (F, lMtilde, vM, vMtilde, F_ce, F_pass, f_L, lMT, vMT, tau_muscle)``
    ``s``, ``sdot``: the normalised tendon forces F~T and their rates with
    ``tendons = "compliant"`` (nm each; size 0 with rigid tendons).
``passive_torques(q, qdot) -> (tau_passive[nq])``
``actuator_torques(a_torque) -> (tau_actuator[nq])``
``joint_torques(q, qdot, a, a_torque, s) -> (tau, tau_muscle, tau_passive, tau_actuator)``
``contact(q, qdot) -> (f_sphere[2 x ns], grf_r[2], grf_l[2], tau_contact[nq], depth[ns], point[2 x ns])``
``dynamics_residual(q, qdot, qddot, a, a_torque, s) -> (residual[nq])``
    ``inverse_dynamics(q, qdot, qddot, contact forces) - tau``.
``activation_dynamics(e, a) -> (adot[nm])``
``torque_activation_dynamics(e_torque, a_torque) -> (a_torque_dot[na])``
``metabolic(q, qdot, a, e, s, sdot) -> (edot, Adot, Mdot, Sdot, Wdot)`` (W per muscle)
``forward_forces(q, qdot, a, s) -> (tau_applied[nq], F[nm])``
    muscle + passive joint torques, what the MuJoCo view applies through
    ``qfrc_applied``; the linear spring and damper of a coordinate marked
    ``forward_joint_passive`` (the toes variant's MTP) are left out, the MJCF
    has them as MuJoCo joint ``stiffness``/``damping``.
``muscle_state_residual(q, qdot, a, s, sdot)``, ``muscle_state_dynamics(q, qdot, a, s)``,
``muscle_state_step(q, qdot, a, s, dt)``, ``muscle_state_initial(q, qdot, a)``
    the compliant tendons' Hill equilibrium, its explicit solution, the
    forward simulation's step and a consistent initial state (see
    :func:`_muscle_state_functions`; empty with rigid tendons).
``signals(q, qdot, qddot, a, e, a_torque, e_torque, s, sdot) -> every named signal``
    outputs named as in ``model.signals()``.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any

import numpy as np

from . import contact as _contact
from . import metabolics as _metabolics
from . import muscles as _muscles
from .skeleton import Kinematics, inverse_dynamics_expr, station_jacobian

#: rad: the smoothing of the knee stop's limit torque, ``0.5 (x + sqrt(x^2 + eps^2))`` for max(x, 0)
STOP_SMOOTHING = 0.01

if TYPE_CHECKING:  # pragma: no cover
    from .parameters import Parameters

__all__ = ["CasadiView", "build_casadi_view"]


class CasadiView:
    """Holds the model's ``casadi.Function`` objects (see the module docstring)."""

    FUNCTIONS = (
        "kinematics",
        "inverse_dynamics",
        "mass_matrix",
        "bias_forces",
        "muscle_geometry",
        "muscle_forces",
        "passive_torques",
        "actuator_torques",
        "joint_torques",
        "contact",
        "dynamics_residual",
        "activation_dynamics",
        "torque_activation_dynamics",
        "metabolic",
        "forward_forces",
        "muscle_state_residual",
        "muscle_state_dynamics",
        "muscle_state_step",
        "muscle_state_initial",
        "signals",
    )

    def __init__(self, params: Parameters, functions: dict[str, Any], info: dict[str, Any]) -> None:
        self.params = params
        self.functions = functions
        self.coordinate_names: list[str] = list(params.coordinates)
        self.muscle_names: list[str] = params.muscle_names()
        self.torque_actuator_names: list[str] = params.torque_actuator_names()
        self.sphere_names: list[str] = [s.name for s in params.spheres]
        self.body_names: list[str] = [b.name for b in params.bodies]
        self.nq = len(self.coordinate_names)
        self.nm = len(self.muscle_names)
        self.na = len(self.torque_actuator_names)
        self.ns = len(self.sphere_names)
        self.info = info
        self.signal_names: list[str] = list(info["signal_names"])
        for name, f in functions.items():
            setattr(self, name, f)

    def __repr__(self) -> str:
        return f"CasadiView(nq={self.nq}, nm={self.nm}, na={self.na}, functions={list(self.functions)})"


def _sym(ca: Any, name: str, n: int) -> Any:
    return ca.SX.sym(name, n)


def _muscle_state_functions(F: dict[str, Any], P: Parameters, q: Any, qdot: Any, a: Any, s: Any, sdot: Any, *,
                            hill: Any, lMT: Any, vMT: Any, geometry: dict[str, Any]) -> None:
    """The Functions of the extra muscle states ``s`` (compliant tendons: F~T; none with rigid tendons).

    * ``muscle_state_residual(q, qdot, a, s, sdot)``: the Hill equilibrium (implicit, collocation);
    * ``muscle_state_dynamics(q, qdot, a, s) -> sdot``: the same equilibrium solved for the fibre
      velocity (:func:`.muscles.solve_fibre_velocity`, unrolled Newton steps), hence ``sdot``
      (explicit, forward simulation); its residual is 0 to round-off;
    * ``muscle_state_step(q, qdot, a, s, dt) -> sdot``: the rate of one linearly implicit
      (Rosenbrock-Euler) step ``s + dt sdot = s + dt (1 - dt J)^-1 f`` with ``f`` the explicit
      dynamics and ``J = df/ds`` (diagonal: each tendon's own), kept at ``s >= 0``; stable at the
      forward simulation's 2 ms where explicit Euler is not (passive muscles: |J| ~ 10^4 1/s);
    * ``muscle_state_initial(q, qdot, a) -> s``: the tendon force in equilibrium with a tendon
      of constant length (``sdot = 0``), by Newton steps from the rigid-tendon force.
    """
    import casadi as ca

    mm = P.muscle_model
    beta = mm["fiber_damping"]
    n_s = s.numel()
    dt = ca.SX.sym("dt")
    if n_s:
        kT = ca.DM([m.tendon_stiffness for m in P.muscles])
        shift = _muscles.tendon_shift(kT)
        lts, width, lopt, vmax = geometry["lts"], geometry["width"], geometry["lopt"], geometry["vmax"]
        lM, cos_alpha, _ = _muscles.compliant_fibre(lMT, vMT, s, ca.SX.zeros(n_s), lts=lts, width=width,
                                                    kT=kT, shift=shift)
        lMt = lM / lopt
        fL, fPE = _muscles.active_force_length(lMt), _muscles.passive_force_length(lMt)
        v_tilde = _muscles.solve_fibre_velocity(a * fL, s / cos_alpha - fPE, beta)
        # f(s, v~) with v~ a free symbol, then v~ = the solution: df/ds by the implicit function
        # theorem on the Hill residual g(s, v~) = 0 (not by differentiating the Newton steps)
        v = ca.SX.sym("v", n_s)
        f_sv = (vMT - v * vmax * lopt / cos_alpha) * _muscles.tendon_stiffness_slope(s, kT, shift) / lts
        g_sv = _muscles.hill_residual(a, fL, _muscles.force_velocity(v), fPE, v, s, cos_alpha, beta)
        J_sv = ca.diag(ca.jacobian(f_sv, s)) - ca.diag(ca.jacobian(f_sv, v)) * ca.diag(ca.jacobian(g_sv, s)) / ca.diag(
            ca.jacobian(g_sv, v))
        f, J = ca.substitute([f_sv, J_sv], [v], [v_tilde])
        s_next = ca.fmax(s + dt * f / (1.0 - dt * ca.fmin(J, 0.0)), 0.0)
        step = (s_next - s) / dt
        # the rigid tendon's normalised force as the start of the equilibrium solve
        lM_r, cos_r, vM_r = _muscles.rigid_fibre(lMT, vMT, lts=lts, width=width)
        v_r, l_r = vM_r / (vmax * lopt), lM_r / lopt
        s0 = ca.fmax(_muscles.fibre_force(a, _muscles.active_force_length(l_r), _muscles.force_velocity(v_r),
                                          _muscles.passive_force_length(l_r), v_r, beta) * cos_r, 0.0)
        R_static = ca.substitute(hill, sdot, ca.DM.zeros(n_s))
        dR = ca.diag(ca.jacobian(R_static, s))
        newton = ca.Function("newton", [q, qdot, a, s], [ca.fmax(s - R_static / dR, 0.0)])
        s_init = s0
        for _ in range(6):
            s_init = newton(q, qdot, a, s_init)
    else:
        f = step = s_init = ca.SX(0, 1)
    F["muscle_state_residual"] = ca.Function(
        "muscle_state_residual", [q, qdot, a, s, sdot], [hill], ["q", "qdot", "a", "s", "sdot"], ["residual"])
    F["muscle_state_dynamics"] = ca.Function(
        "muscle_state_dynamics", [q, qdot, a, s], [f], ["q", "qdot", "a", "s"], ["sdot"])
    F["muscle_state_step"] = ca.Function(
        "muscle_state_step", [q, qdot, a, s, dt], [step], ["q", "qdot", "a", "s", "dt"], ["sdot"])
    F["muscle_state_initial"] = ca.Function(
        "muscle_state_initial", [q, qdot, a], [s_init], ["q", "qdot", "a"], ["s"])


def build_casadi_view(params: Parameters) -> CasadiView:
    import casadi as ca

    P = params
    nq = len(P.coordinates)
    nm = len(P.muscles)
    na = len(P.torque_actuators)
    ns = len(P.spheres)
    q = _sym(ca, "q", nq)
    qdot = _sym(ca, "qdot", nq)
    qddot = _sym(ca, "qddot", nq)
    a = _sym(ca, "a", nm)
    e = _sym(ca, "e", nm)
    a_t = _sym(ca, "a_torque", na)
    e_t = _sym(ca, "e_torque", na)
    f_sph = ca.SX.sym("f_sphere", 2, ns)
    # extra muscle states (compliant tendons: the normalised tendon forces) and their rates;
    # size 0 with rigid tendons, so every Function has the same inputs for both variants
    compliant = P.tendons == "compliant"
    n_s = nm if compliant else 0
    s_m = _sym(ca, "s", n_s)
    sdot_m = _sym(ca, "sdot", n_s)
    F: dict[str, Any] = {}

    # --------------------------------------------------------------- kinematics
    kin = Kinematics(P, q)
    sphere_pos = ca.horzcat(*[kin.point(s.body, ca.DM(s.pos)) for s in P.spheres])
    origins = ca.horzcat(*[kin.origin[b.name] for b in P.bodies])
    angles = ca.vertcat(*[kin.theta[b.name] for b in P.bodies])
    clearance = sphere_pos[1, :].T - ca.DM([s.radius for s in P.spheres])
    F["kinematics"] = ca.Function(
        "kinematics",
        [q],
        [kin.whole_body_com(), clearance, sphere_pos, origins, angles],
        ["q"],
        ["com", "clearance", "sphere_pos", "body_origin", "body_angle"],
    )

    # --------------------------------------------------------------- contact
    f_list, points, depths = [], [], []
    slip_power = ca.SX.zeros(1)
    for k, s in enumerate(P.spheres):
        centre = sphere_pos[:, k]
        v_centre = ca.mtimes(ca.jacobian(centre, q), qdot)
        omega = ca.mtimes(ca.jacobian(kin.theta[s.body], q), qdot)
        f, pt, depth, v_slip = _contact.sphere_force(centre, v_centre, omega, s.radius, P.contact)
        f_list.append(f)
        points.append(pt)
        depths.append(depth)
        slip_power -= f[0] * v_slip  # the power the sphere's friction dissipates (>= 0)
    f_contact = ca.horzcat(*f_list)
    tau_contact = ca.SX.zeros(nq)
    for s, pt, f in zip(P.spheres, points, f_list):
        tau_contact += ca.mtimes(station_jacobian(kin, s.body, pt).T, f)
    grf = {}
    for side in ("r", "l"):
        cols = [k for k, s in enumerate(P.spheres) if s.side == side]
        grf[side] = sum((f_list[k] for k in cols), ca.SX.zeros(2))
    F["contact"] = ca.Function(
        "contact",
        [q, qdot],
        [f_contact, grf["r"], grf["l"], tau_contact, ca.vertcat(*depths), ca.horzcat(*points)],
        ["q", "qdot"],
        ["f_sphere", "grf_r", "grf_l", "tau_contact", "depth", "point"],
    )

    # --------------------------------------------------------------- inverse dynamics
    # External forces act at the contact points the contact model uses.
    tau_id = inverse_dynamics_expr(
        P, q, qdot, qddot, [(s.body, pt) for s, pt in zip(P.spheres, points)], [f_sph[:, k] for k in range(ns)]
    )
    F["inverse_dynamics"] = ca.Function(
        "inverse_dynamics", [q, qdot, qddot, f_sph], [tau_id], ["q", "qdot", "qddot", "f_sphere"], ["tau_id"]
    )
    tau_free = inverse_dynamics_expr(P, q, qdot, qddot)
    M = ca.jacobian(tau_free, qddot)
    M = ca.substitute(M, qdot, ca.DM.zeros(nq))  # M(q) has no qdot; makes that explicit
    F["mass_matrix"] = ca.Function("mass_matrix", [q], [M], ["q"], ["M"])
    bias = ca.substitute(tau_free, qddot, ca.DM.zeros(nq))
    F["bias_forces"] = ca.Function("bias_forces", [q, qdot], [bias], ["q", "qdot"], ["bias"])

    # --------------------------------------------------------------- muscles
    local = Kinematics(P, q, floating=False)
    k_cond = P.muscle_model.get("conditional_smoothing", 10.0)

    def path_length(path: Any) -> Any:
        pts = [local.path_point(p) for p in path]
        length = 0
        for p0, p1 in itertools.pairwise(pts):
            d = p1 - p0
            length = length + ca.sqrt(d[0] ** 2 + d[1] ** 2)
        return length

    lMT_list = []
    for m in P.muscles:
        length = path_length(m.path)
        if m.conditional is not None:
            # smooth ConditionalPathPoint: blend the paths with and without it
            _, coord, lo, hi = m.conditional
            qc = q[P.coordinate_index(coord)]
            r_lo, r_hi = P.ranges[coord]
            w = 1
            if lo > r_lo:
                w = w * (0.5 + 0.5 * ca.tanh(k_cond * (qc - lo)))
            if hi < r_hi:
                w = w * (0.5 + 0.5 * ca.tanh(k_cond * (hi - qc)))
            length = w * length + (1 - w) * path_length(m.path_without_conditional())
        lMT_list.append(length)
    lMT = ca.vertcat(*lMT_list)
    R = -ca.jacobian(lMT, q)
    F["muscle_geometry"] = ca.Function("muscle_geometry", [q], [lMT, R], ["q"], ["lMT", "R"])

    mm = P.muscle_model
    Fmax = ca.DM([m.max_isometric_force for m in P.muscles])
    lopt = ca.DM([m.optimal_fiber_length for m in P.muscles])
    lts = ca.DM([m.tendon_slack_length for m in P.muscles])
    width = ca.DM([m.optimal_fiber_length * np.sin(m.pennation_angle) for m in P.muscles])
    vmax = ca.DM([m.max_contraction_velocity for m in P.muscles])
    beta = mm["fiber_damping"]
    vMT = -ca.mtimes(R, qdot)
    if compliant:
        # De Groote 2016 compliant tendon: the normalised tendon force s = F~T is the state
        kT = ca.DM([m.tendon_stiffness for m in P.muscles])
        shift = _muscles.tendon_shift(kT)
        lM, cos_alpha, vM = _muscles.compliant_fibre(lMT, vMT, s_m, sdot_m, lts=lts, width=width, kT=kT, shift=shift)
    else:
        lM, cos_alpha, vM = _muscles.rigid_fibre(lMT, vMT, lts=lts, width=width)
    lMtilde = lM / lopt
    vMtilde = vM / (vmax * lopt)
    fL = _muscles.active_force_length(lMtilde)
    fV = _muscles.force_velocity(vMtilde)
    fPE = _muscles.passive_force_length(lMtilde)
    F_ce = Fmax * a * fL * fV
    F_pass = Fmax * fPE
    if compliant:
        F_mus = Fmax * s_m
        hill = _muscles.hill_residual(a, fL, fV, fPE, vMtilde, s_m, cos_alpha, beta)
    else:
        # (F_ce + F_pass + F_max beta v~) cos(alpha): fibre_force times F_max, summed in this
        # order so that the rigid model stays bit for bit what it was
        F_fibre = F_ce + F_pass + Fmax * beta * vMtilde
        F_mus = F_fibre * cos_alpha
        hill = ca.SX(0, 1)
    tau_muscle = ca.mtimes(R.T, F_mus)
    F["muscle_forces"] = ca.Function(
        "muscle_forces",
        [q, qdot, a, s_m, sdot_m],
        [F_mus, lMtilde, vM, vMtilde, F_ce, F_pass, fL, lMT, vMT, tau_muscle],
        ["q", "qdot", "a", "s", "sdot"],
        ["F", "lMtilde", "vM", "vMtilde", "F_ce", "F_pass", "f_L", "lMT", "vMT", "tau_muscle"],
    )
    _muscle_state_functions(F, P, q, qdot, a, s_m, sdot_m, hill=hill, lMT=lMT, vMT=vMT,
                            geometry={"lts": lts, "width": width, "lopt": lopt, "vmax": vmax})

    # --------------------------------------------------------------- passive, actuators
    tp = []
    for i, c in enumerate(P.coordinates):
        spec = P.passive.get(c)
        if spec is None:
            tp.append(ca.SX(0))
            continue
        k, th, d = spec["k"], spec["theta"], spec["damping"]
        torque = k[0] * ca.exp(k[1] * (q[i] - th[1])) + k[2] * ca.exp(k[3] * (q[i] - th[0])) - d * qdot[i]
        if spec.get("stiffness"):  # linear spring about 0 (the toes variant's MTP joint)
            torque = torque - spec["stiffness"] * q[i]
        if "stop" in spec:  # a limit torque from the stop angle on (the knee stop; README, "Knee stop")
            q_stop, k_stop = spec["stop"]
            over = q[i] - q_stop
            # a smooth max(over, 0): within 0.05 deg of it from 2 deg on either side of the stop (README)
            torque = torque - k_stop * 0.5 * (over + ca.sqrt(over**2 + STOP_SMOOTHING**2))
        tp.append(torque)
    tau_passive = ca.vertcat(*tp)
    F["passive_torques"] = ca.Function("passive_torques", [q, qdot], [tau_passive], ["q", "qdot"], ["tau_passive"])

    B = np.zeros((nq, na))
    for j, act in enumerate(P.torque_actuators):
        B[P.coordinate_index(act.coordinate), j] = act.max_torque
    tau_act = ca.mtimes(ca.DM(B), a_t)
    F["actuator_torques"] = ca.Function("actuator_torques", [a_t], [tau_act], ["a_torque"], ["tau_actuator"])

    tau = tau_muscle + tau_passive + tau_act
    F["joint_torques"] = ca.Function(
        "joint_torques",
        [q, qdot, a, a_t, s_m],
        [tau, tau_muscle, tau_passive, tau_act],
        ["q", "qdot", "a", "a_torque", "s"],
        ["tau", "tau_muscle", "tau_passive", "tau_actuator"],
    )
    # What the MuJoCo view applies through qfrc_applied: everything but the joint springs and
    # dampers that the MJCF carries as MuJoCo joint stiffness/damping (``forward_joint_passive``).
    tau_applied = tau_muscle + tau_passive
    joint_passive = [
        (i, spec) for i, c in enumerate(P.coordinates) if (spec := P.passive.get(c)) and spec.get("forward_joint_passive")
    ]
    if joint_passive:
        lin = ca.SX.zeros(nq)
        for i, spec in joint_passive:
            lin[i] = spec.get("stiffness", 0.0) * q[i] + spec["damping"] * qdot[i]
        tau_applied = tau_applied + lin
    F["forward_forces"] = ca.Function(
        "forward_forces", [q, qdot, a, s_m], [tau_applied, F_mus], ["q", "qdot", "a", "s"], ["tau_applied", "F"]
    )

    # --------------------------------------------------------------- implicit dynamics
    residual = ca.substitute(tau_id, f_sph, f_contact) - tau
    F["dynamics_residual"] = ca.Function(
        "dynamics_residual",
        [q, qdot, qddot, a, a_t, s_m],
        [residual],
        ["q", "qdot", "qddot", "a", "a_torque", "s"],
        ["residual"],
    )

    # --------------------------------------------------------------- activation dynamics
    adot = _muscles.activation_rate(
        e, a, mm["activation_time_constant"], mm["deactivation_time_constant"], mm["activation_smoothing"]
    )
    F["activation_dynamics"] = ca.Function("activation_dynamics", [e, a], [adot], ["e", "a"], ["adot"])
    tau_c = ca.DM([act.time_constant for act in P.torque_actuators])
    a_t_dot = (e_t - a_t) / tau_c
    F["torque_activation_dynamics"] = ca.Function(
        "torque_activation_dynamics", [e_t, a_t], [a_t_dot], ["e_torque", "a_torque"], ["a_torque_dot"]
    )

    # --------------------------------------------------------------- metabolics
    mass = ca.DM([m.mass for m in P.muscles])
    st = ca.DM([m.slow_twitch for m in P.muscles])
    # the heat's drive: the excitation (Bhargava's u) or, as Falisse et al. 2019's code, the activation
    drive = a if P.metabolic_drive == "activation" else e
    edot, Adot, Mdot, Sdot, Wdot = _metabolics.bhargava2004(
        drive, a, lMtilde, vM, F_ce, F_pass, fL, Fmax, mass, st, mm["metabolic_smoothing"]
    )
    F["metabolic"] = ca.Function(
        "metabolic",
        [q, qdot, a, e, s_m, sdot_m],
        [edot, Adot, Mdot, Sdot, Wdot],
        ["q", "qdot", "a", "e", "s", "sdot"],
        ["edot", "Adot", "Mdot", "Sdot", "Wdot"],
    )

    # --------------------------------------------------------------- all signals
    arm_idx = [j for j, act in enumerate(P.torque_actuators) if P.canonical(act.coordinate).startswith("arm_flex")]
    sig = {
        "q": q,
        "qdot": qdot,
        "qddot": qddot,
        "a": a,
        "e": e,
        "adot": adot,
        "a_torque": a_t,
        "e_torque": e_t,
        "a_arms": a_t[arm_idx],
        "e_arms": e_t[arm_idx],
        "F_muscle": F_mus,
        "lMtilde": lMtilde,
        "vM": vM,
        "vMtilde": vMtilde,
        "tau": tau,
        "tau_muscle": tau_muscle,
        "tau_passive": tau_passive,
        "tau_actuator": tau_act,
        "grf_r": grf["r"],
        "grf_l": grf["l"],
        "edot": edot,
        "com": kin.whole_body_com(),
        "slip_power": slip_power,
    }
    if compliant:  # the muscle states and their rates (rigid tendons have none: no signal)
        sig["s"] = s_m
        sig["sdot"] = sdot_m
    F["signals"] = ca.Function(
        "signals",
        [q, qdot, qddot, a, e, a_t, e_t, s_m, sdot_m],
        list(sig.values()),
        ["q", "qdot", "qddot", "a", "e", "a_torque", "e_torque", "s", "sdot"],
        list(sig),
        {"allow_duplicate_io_names": True},  # outputs q, a... echo inputs by design
    )
    info = {"arm_actuator_index": arm_idx, "signal_names": list(sig)}
    return CasadiView(P, F, info)
