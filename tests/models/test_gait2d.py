"""gait2d: the CasADi view against MuJoCo, muscle geometry, contact, mirror, scaling."""

from __future__ import annotations

import pickle
import subprocess
import sys

import numpy as np
import pytest

casadi = pytest.importorskip("casadi")
mujoco = pytest.importorskip("mujoco")

from paretogait_plugins.models.gait2d import Gait2D
from scipy.optimize import brentq, fsolve

#: gait2d's variants (settings of a study's [model] table) besides the default model
VARIANTS = {"toes": {"toes": True}, "compliant": {"tendons": "compliant"},
            "falisse2019": {"contact": "falisse2019"}}


@pytest.fixture(scope="module", params=["default", *VARIANTS])
def model(request, gait2d) -> Gait2D:
    """Every model test runs for every variant: the default model, ``toes=True``,
    ``tendons="compliant"`` and ``contact="falisse2019"``."""
    return gait2d if request.param == "default" else Gait2D(**VARIANTS[request.param])


def _s(view, q: np.ndarray, qd: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The model's extra muscle states in equilibrium at (q, qdot, a) (compliant tendons; none when rigid)."""
    return np.asarray(view.muscle_state_initial(q=q, qdot=qd, a=a)["s"]).ravel()


def _muscle_forces(view, q: np.ndarray, qd: np.ndarray, a: np.ndarray) -> dict:
    """``muscle_forces`` at (q, qdot, a) with the muscle states of :func:`_s` (tendon at rest)."""
    s = _s(view, q, qd, a)
    return view.muscle_forces(q=q, qdot=qd, a=a, s=s, sdot=np.zeros(s.size))


@pytest.fixture(scope="module")
def view(model: Gait2D):
    return model.casadi_view()


def _random_states(model: Gait2D, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    P = model.parameters()
    lo = np.array([P.ranges[c][0] for c in P.coordinates])
    hi = np.array([P.ranges[c][1] for c in P.coordinates])
    rng = np.random.default_rng(seed)
    q = rng.uniform(lo, hi, size=(n, lo.size))
    qdot = rng.normal(0.0, 3.0, size=(n, lo.size))
    qddot = rng.normal(0.0, 20.0, size=(n, lo.size))
    return q, qdot, qddot


# ------------------------------------------------------------- skeleton
def test_inverse_dynamics_matches_mj_inverse(model: Gait2D, view) -> None:
    mv = model.mujoco_view()
    m = mv.model
    m_opt_flags = m.opt.disableflags
    m.opt.disableflags = (m_opt_flags | mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
                          | mujoco.mjtDisableBit.mjDSBL_SPRING | mujoco.mjtDisableBit.mjDSBL_DAMPER)  # the toes' MuJoCo joint spring/damper
    try:
        d = mujoco.MjData(m)
        Q, Qd, Qdd = _random_states(model, 200, seed=1)
        errors = []
        for q, qd, qdd in zip(Q, Qd, Qdd):
            d.qpos[:] = mv.q_to_qpos(q)
            d.qvel[:] = mv.qdot_to_qvel(qd)
            d.qacc[:] = mv.qdot_to_qvel(qdd)
            mujoco.mj_inverse(m, d)
            tau_mj = mv.qvel_to_qdot(d.qfrc_inverse)
            tau = np.asarray(view.inverse_dynamics(q, qd, qdd, np.zeros((2, view.ns)))).ravel()
            errors.append(np.linalg.norm(tau - tau_mj) / np.linalg.norm(tau_mj))
    finally:
        m.opt.disableflags = m_opt_flags
    assert max(errors) < 1e-6, f"max relative error {max(errors):.3g}"


def test_mass_matrix_and_bias_reproduce_inverse_dynamics(model: Gait2D, view) -> None:
    Q, Qd, Qdd = _random_states(model, 5, seed=2)
    for q, qd, qdd in zip(Q, Qd, Qdd):
        M = np.asarray(view.mass_matrix(q))
        bias = np.asarray(view.bias_forces(q, qd)).ravel()
        tau = np.asarray(view.inverse_dynamics(q, qd, qdd, np.zeros((2, view.ns)))).ravel()
        np.testing.assert_allclose(M @ qdd + bias, tau, rtol=1e-10, atol=1e-8)
        assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)


def test_total_mass_and_mjcf_inertias(model: Gait2D) -> None:
    mv = model.mujoco_view()
    P = model.parameters()
    assert abs(P.total_mass - model.body_mass) < 1e-9
    assert abs(float(np.sum(mv.model.body_mass)) - model.body_mass) < 1e-9
    for b in P.bodies:
        bid = mv.model.body(b.name).id
        assert mv.model.body_mass[bid] == pytest.approx(b.mass)
        assert mv.model.body_inertia[bid][1] == pytest.approx(b.inertia)


# ------------------------------------------------------------- muscles
def test_moment_arms_equal_minus_dl_dq(model: Gait2D, view) -> None:
    Q, _, _ = _random_states(model, 8, seed=3)
    h = 1e-6
    for q in Q:
        _, R = view.muscle_geometry(q)
        R = np.asarray(R)
        for j in range(view.nq):
            dq = np.zeros(view.nq)
            dq[j] = h
            lp = np.asarray(view.muscle_geometry(q + dq)[0]).ravel()
            lm = np.asarray(view.muscle_geometry(q - dq)[0]).ravel()
            fd = -(lp - lm) / (2 * h)
            np.testing.assert_allclose(R[:, j], fd, atol=1e-7, err_msg=f"coordinate {j}")


def test_moment_arm_signs_in_neutral_pose(model: Gait2D, view) -> None:
    """Anatomical sanity: extensors/flexors have the OpenSim-convention signs."""
    R = np.asarray(view.muscle_geometry(np.zeros(view.nq))[1])
    names = model.muscle_names()
    c = model.coordinate_names()

    def r(muscle: str, coord: str) -> float:
        return float(R[names.index(muscle), c.index(coord)])

    assert r("hamstrings_r", "hip_flexion_r") < -0.03 and r("hamstrings_r", "knee_angle_r") < -0.01
    assert r("gluteus_maximus_r", "hip_flexion_r") < -0.03
    assert r("iliopsoas_r", "hip_flexion_r") > 0.02
    assert r("rectus_femoris_r", "hip_flexion_r") > 0.02 and r("rectus_femoris_r", "knee_angle_r") > 0.02
    assert r("vasti_r", "knee_angle_r") > 0.02 and r("vasti_r", "hip_flexion_r") == 0.0
    assert r("gastrocnemius_r", "ankle_angle_r") < -0.03 and r("soleus_r", "ankle_angle_r") < -0.03
    assert r("tibialis_anterior_r", "ankle_angle_r") > 0.03
    # lengths do not depend on the pelvis coordinates at all (structurally)
    assert np.all(R[:, :3] == 0.0)


def test_muscle_force_curves(model: Gait2D, view) -> None:
    q = np.zeros(view.nq)
    F0 = np.asarray(_muscle_forces(view, q, np.zeros(view.nq), np.zeros(view.nm))["F"]).ravel()
    F1 = np.asarray(_muscle_forces(view, q, np.zeros(view.nq), np.ones(view.nm))["F"]).ravel()
    Fmax = np.array([m.max_isometric_force for m in model.parameters().muscles])
    assert np.all(F1 > F0)
    assert np.all(F1 - F0 <= Fmax * 1.01)  # at most F_max * f_L * f_V(0) * cos(alpha)
    # shortening lowers the force, lengthening raises it (force-velocity)
    qd = np.zeros(view.nq)
    qd[model.coordinate_names().index("knee_angle_r")] = 2.0  # knee extending: vasti shorten
    iv = model.muscle_names().index("vasti_r")
    Fs = np.asarray(_muscle_forces(view, q, qd, np.ones(view.nm))["F"]).ravel()[iv]
    Fl = np.asarray(_muscle_forces(view, q, -qd, np.ones(view.nm))["F"]).ravel()[iv]
    assert Fs < F1[iv] < Fl


def test_activation_dynamics_time_constants(model: Gait2D, view) -> None:
    sim = model.mujoco_view().simulator()
    e = np.linspace(0, 1, view.nm)
    a = np.linspace(1, 0, view.nm) * 0.9 + 0.05
    np.testing.assert_allclose(
        sim.activation_rate(e, a), np.asarray(view.activation_dynamics(e, a)).ravel(), rtol=1e-12
    )
    # activating from 0 with e = 1: initial rate about 1/(tau_act * 0.5); deactivating: a*0.5/... etc.
    up = float(view.activation_dynamics(np.ones(1) * 1.0, np.zeros(1))[0])
    assert up == pytest.approx(1.0 / (0.015 * 0.5), rel=1e-3)


def test_torque_actuator_dynamics_match_mujoco_filter(model: Gait2D, view) -> None:
    mv = model.mujoco_view()
    d = mujoco.MjData(mv.model)
    d.ctrl[:] = [0.5, 1.0, -1.0]
    dt = mv.model.opt.timestep
    a = np.zeros(view.na)
    for _ in range(20):
        mujoco.mj_step(mv.model, d)
        a = a + dt * np.asarray(view.torque_activation_dynamics(d.ctrl, a)).ravel()
    order = [mv.actuator_names.index(n) for n in model.torque_actuator_names()]
    np.testing.assert_allclose(np.asarray(d.act)[order], a, rtol=1e-10, atol=1e-12)


def test_mujoco_applies_the_documented_muscle_model(model: Gait2D, view) -> None:
    mv = model.mujoco_view()
    Q, Qd, _ = _random_states(model, 5, seed=4)
    a = np.random.default_rng(5).uniform(0, 1, view.nm)
    d = mujoco.MjData(mv.model)
    for q, qd in zip(Q, Qd):
        s = _s(view, q, qd, a)
        qfrc, F = mv.applied_forces(mv.q_to_qpos(q), mv.qdot_to_qvel(qd), a, s)
        d.qpos[:], d.qvel[:] = mv.q_to_qpos(q), mv.qdot_to_qvel(qd)
        mujoco.mj_forward(mv.model, d)  # qfrc_passive: MuJoCo joint springs/dampers (toes variant's MTP)
        jt = view.joint_torques(q=q, qdot=qd, a=a, a_torque=np.zeros(view.na), s=s)
        np.testing.assert_allclose(mv.qvel_to_qdot(qfrc + d.qfrc_passive),
                                   np.asarray(jt["tau_muscle"] + jt["tau_passive"]).ravel(), rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(F, np.asarray(_muscle_forces(view, q, qd, a)["F"]).ravel(), rtol=1e-12)


# ------------------------------------------------------------- contact
def _rigid_standing_pose(model: Gait2D, view) -> np.ndarray:
    """Upright pose, every joint at 0 except the ankles, which lean the body so
    that its COM lies 40 % of the way from heel to ball, with both spheres of
    each foot touching the ground."""
    P = model.parameters()
    c = model.coordinate_names()
    foot = P.feet()[model.layout().sides[0].name]
    on_foot = sorted((s for s in P.spheres if s.body == foot), key=lambda s: s.pos[0])
    heel, ball = on_foot[0], on_foot[-1]  # the rearmost and foremost sphere of the foot proper
    h, b = np.array(heel.pos), np.array(ball.pos)
    dh, db = h[1] - heel.radius, b[1] - ball.radius
    phi = -np.arctan2(db - dh, b[0] - h[0])  # foot angle that levels both spheres

    def pose(tilt: float) -> np.ndarray:
        q = np.zeros(len(c))
        q[c.index("pelvis_tilt")] = tilt
        q[c.index("ankle_angle_r")] = q[c.index("ankle_angle_l")] = phi - tilt
        return q

    def frac(tilt: float) -> float:
        k = view.kinematics(q=pose(tilt))
        com, sp = k["com"], np.asarray(k["sphere_pos"])
        return (float(com[0]) - sp[0, 0]) / (sp[0, 1] - sp[0, 0])

    q = pose(brentq(lambda t: frac(t) - 0.4, -0.4, 0.4))
    sp = np.asarray(view.kinematics(q=q)["sphere_pos"])
    q[c.index("pelvis_ty")] -= min(sp[1, k] - s.radius for k, s in enumerate(P.spheres))
    return q


def _default_foot_only(model: Gait2D) -> None:
    """The heel-and-ball standing tests and their 1 cm / 3 s limits are the default foot's; the
    falisse2019 foot (softer, six spheres) stands, drops and slips in test_gait2d_contact.py."""
    if model.contact != "default":
        pytest.skip("default-foot test: the falisse2019 foot has its own in tests/models/test_gait2d_contact.py")


def test_rigid_drop_comes_to_rest_in_mujoco(model: Gait2D, view) -> None:
    _default_foot_only(model)
    q0 = _rigid_standing_pose(model, view)
    c = model.coordinate_names()
    locked = {name: float(q0[i]) for i, name in enumerate(c) if not name.startswith("pelvis")}
    mv = model.mujoco_view(locked=locked)
    m, d = mv.model, mujoco.MjData(mv.model)
    assert m.nq == 3  # rigid body in the plane
    q_drop = q0.copy()
    q_drop[c.index("pelvis_ty")] += 0.05
    d.qpos[:] = mv.q_to_qpos(q_drop)
    for _ in range(int(3.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert np.max(np.abs(d.qvel)) < 1e-3, "not at rest"
    feet = set(model.parameters().feet().values())
    on_foot = np.array([s.body in feet for s in model.parameters().spheres])
    gids = [mv.sphere_geoms[s.name] for s in model.parameters().spheres]
    depth = np.array([m.geom_size[g][0] - d.geom_xpos[g][2] for g in gids])
    assert np.all(depth < 0.01), depth
    assert np.all(depth[on_foot] > 0), "every sphere of the foot proper should carry load"
    # toes variant: on three coplanar spheres the rigid body rests on two; the toe touches within 0.5 mm
    assert np.all(np.abs(depth[~on_foot]) < 5e-4), depth
    cf = mv.contact_forces(d)
    ratio = (cf["grf_r"][1] + cf["grf_l"][1]) / model.weight
    assert abs(ratio - 1.0) < 0.05, ratio


def test_casadi_contact_balances_body_weight_with_small_penetration(model: Gait2D, view) -> None:
    _default_foot_only(model)
    q0 = _rigid_standing_pose(model, view)
    c = model.coordinate_names()
    iy, it = c.index("pelvis_ty"), c.index("pelvis_tilt")
    zero = np.zeros(view.nq)

    def residual(x: np.ndarray) -> np.ndarray:
        q = q0.copy()
        q[iy], q[it] = x
        f = view.contact(q, zero)[0]
        return np.asarray(view.inverse_dynamics(q, zero, zero, f)).ravel()[[iy, it]]

    x, _info, ok, msg = fsolve(residual, [q0[iy], q0[it]], full_output=True)
    if model.toes:
        # Measured: the pelvis-tilt residual stays at -2.69 N m (the smooth contact's force on a
        # lifted sphere, (d^2 + cf)^(3/4) (1/2 + 1/2 tanh(300 d)), is not 0 for d < 0, and the toe
        # sphere has the longest lever).  Strict: the test fails once the toes variant stands.
        assert ok != 1
        pytest.xfail("toes variant: no rigid standing equilibrium on three smooth spheres (residual 2.69 N m)")
    assert ok == 1, msg
    q = q0.copy()
    q[iy], q[it] = x
    _f, grf_r, grf_l, _, depth, _ = view.contact(q, zero)
    total = float(grf_r[1] + grf_l[1])
    assert total == pytest.approx(model.weight, rel=1e-6)
    assert np.all(np.asarray(depth) < 0.01), np.asarray(depth).ravel()
    assert abs(float(grf_r[0])) < 1e-6  # no slip, no friction


def test_contact_is_smooth_and_friction_opposes_slip(model: Gait2D, view) -> None:
    q = _rigid_standing_pose(model, view)
    qd = np.zeros(view.nq)
    qd[0] = 0.5  # sliding forward
    f = np.asarray(view.contact(q, qd)[0])
    assert np.all(f[0] < 0) and np.all(f[1] > 0)
    # differentiable everywhere: the Jacobian exists and is finite across touch-down
    qs = casadi.SX.sym("q", view.nq)
    J = casadi.Function("J", [qs], [casadi.jacobian(view.contact(qs, casadi.DM(qd))[0], qs)])
    for dy in (-0.02, 0.0, 1e-9, 0.005):
        q2 = q.copy()
        q2[1] += dy
        assert np.all(np.isfinite(np.asarray(J(q2))))


# ------------------------------------------------------------- mirror
def test_mirror_is_an_involution(model: Gait2D) -> None:
    mir = model.mirror
    rng = np.random.default_rng(6)
    nq, nm, na = len(model.coordinate_names()), len(model.muscle_names()), len(model.torque_actuator_names())
    for signal, n in (("q", nq), ("a", nm), ("a_torque", na), ("e", nm)):
        x = rng.normal(size=n)
        np.testing.assert_array_equal(mir.apply(signal, mir.apply(signal, x)), x)
        P = mir.matrix(signal)
        np.testing.assert_array_equal(P @ P, np.eye(n))
    q = casadi.SX.sym("q", nq)
    twice = casadi.Function("f", [q], [mir.apply("q", mir.apply("q", q))])
    x = rng.normal(size=nq)
    np.testing.assert_allclose(np.asarray(twice(x)).ravel(), x)


def test_mirror_maps_right_stance_to_left_stance(model: Gait2D, view) -> None:
    c = model.coordinate_names()
    q = _rigid_standing_pose(model, view)
    # right stance: left leg swinging (hip flexed, knee flexed), arms opposite
    q[c.index("hip_flexion_l")] = 0.6
    q[c.index("knee_angle_l")] = -1.2
    q[c.index("arm_flex_r")] = 0.3
    q[c.index("arm_flex_l")] = -0.2
    qd = np.linspace(-1, 1, view.nq)
    a = np.linspace(0.01, 0.9, view.nm)
    a_t = np.array([0.1, 0.2, -0.3])
    mir = model.mirror
    qm, qdm, am, atm = mir.mirror_state(q, qd, a, a_t)
    _, grf_r, grf_l, _, _, _ = view.contact(q, qd)
    _, grf_rm, grf_lm, _, _, _ = view.contact(qm, qdm)
    assert float(grf_r[1]) > 100 and abs(float(grf_l[1])) < 1.0  # left foot in the air
    np.testing.assert_allclose(np.asarray(grf_lm).ravel(), np.asarray(grf_r).ravel(), rtol=1e-12)
    np.testing.assert_allclose(np.asarray(grf_rm).ravel(), np.asarray(grf_l).ravel(), atol=1e-9)
    # muscle forces of the mirrored state are the mirrored muscle forces
    s = _s(view, q, qd, a)
    sdot = np.linspace(-2.0, 2.0, s.size)
    sm, sdm = mir.apply("s", s), mir.apply("sdot", sdot)
    np.testing.assert_allclose(_s(view, qm, qdm, am), sm, rtol=1e-12, atol=1e-12)
    mf = view.muscle_forces(q=q, qdot=qd, a=a, s=s, sdot=sdot)
    mfm = view.muscle_forces(q=qm, qdot=qdm, a=am, s=sm, sdot=sdm)
    for name, sig in (("F", "F_muscle"), ("vM", "vM"), ("lMtilde", "lMtilde")):
        np.testing.assert_allclose(np.asarray(mfm[name]).ravel(), mir.apply(sig, np.asarray(mf[name]).ravel()),
                                   rtol=1e-12, atol=1e-12, err_msg=name)
    np.testing.assert_allclose(
        np.asarray(view.actuator_torques(atm)).ravel(), mir.apply("tau", np.asarray(view.actuator_torques(a_t)).ravel())
    )
    assert model.muscle_names()[mir.muscle_perm[0]] == "hamstrings_l"


# ------------------------------------------------------------- scaling
def test_scaling_by_body_mass_and_height() -> None:
    ref = Gait2D(body_mass=75.0, height=1.75).parameters()
    k_m, k_h = 1.2, 1.1
    sc = Gait2D(body_mass=75.0 * k_m, height=1.75 * k_h).parameters()
    assert sc.total_mass == pytest.approx(75.0 * k_m)
    for b0, b1 in zip(ref.bodies, sc.bodies):
        assert b1.mass == pytest.approx(k_m * b0.mass)
        np.testing.assert_allclose(b1.com, k_h * np.array(b0.com), atol=1e-12)
        np.testing.assert_allclose(b1.joint_pos, k_h * np.array(b0.joint_pos), atol=1e-12)
        assert b1.inertia == pytest.approx(k_m * k_h**2 * b0.inertia)
    for s0, s1 in zip(ref.spheres, sc.spheres):
        np.testing.assert_allclose(s1.pos, k_h * np.array(s0.pos))
    for m0, m1 in zip(ref.muscles, sc.muscles):
        assert m1.max_isometric_force == pytest.approx(k_m ** (2 / 3) * m0.max_isometric_force)
        assert m1.optimal_fiber_length == pytest.approx(k_h * m0.optimal_fiber_length)
        assert m1.tendon_slack_length == pytest.approx(k_h * m0.tendon_slack_length)
    # Winter's fractions at the reference subject
    thigh = ref.body("tibia_r").joint_pos
    assert np.hypot(*thigh) == pytest.approx(0.245 * 1.75)
    assert ref.body("femur_r").mass == pytest.approx(0.100 * 75.0)


def test_invalid_subject_is_an_input_error() -> None:
    from paretogait.errors import InputError

    with pytest.raises(InputError, match="body_mass"):
        Gait2D(body_mass=-1.0).parameters()


# ------------------------------------------------------------- metabolics, signals
def test_metabolic_rate_is_positive_and_grows_with_excitation(model: Gait2D, view) -> None:
    Q, Qd, _ = _random_states(model, 20, seed=7)
    for q, qd in zip(Q, Qd):
        def edot(level: float, q=q, qd=qd) -> np.ndarray:
            a = np.full(view.nm, level)
            s = _s(view, q, qd, a)
            return np.asarray(view.metabolic(q=q, qdot=qd, a=a, e=a, s=s, sdot=np.zeros(s.size))["edot"]).ravel()

        lo, hi = edot(0.1), edot(0.6)
        assert np.all(lo > 0) and np.all(hi > 0)
        assert hi.sum() > lo.sum()


def test_chattering_excitation_lowers_the_excitation_driven_heat_only(gait2d) -> None:
    """The loophole ``metabolic_drive = "activation"`` closes (README, "Metabolic rate"): an
    excitation alternating from node to node (trapezoidal activation defects balanced, so the
    activation stays put) has a mean below the activation it holds, and its mean
    excitation-driven heat is below that of the steady excitation; driven by the activation,
    the heat does not see the excitation at all."""
    by_activation = Gait2D(metabolic_drive="activation")
    f_act = gait2d.casadi_view().functions["activation_dynamics"]
    q, qd, _ = _random_states(gait2d, 1, seed=3)
    q, qd = q[0], qd[0]
    a = np.full(gait2d.layout().nm, 0.2)
    low = np.full_like(a, 0.05)
    rate_low = np.asarray(f_act(e=low, a=a)["adot"]).ravel()
    # the high excitation whose activation rate cancels the low one's
    high = np.array([brentq(lambda x, i=i: float(np.asarray(f_act(e=np.full_like(a, x), a=a)["adot"]).ravel()[i])
                            + rate_low[i], 0.2, 1.0) for i in range(a.size)])
    assert np.all((low + high) / 2 < a - 0.02)  # the mean excitation is below the activation it holds

    def heat(model: Gait2D, e: np.ndarray) -> np.ndarray:
        view = model.casadi_view()
        s = _s(view, q, qd, a)
        out = view.metabolic(q=q, qdot=qd, a=a, e=e, s=s, sdot=np.zeros(s.size))
        return np.asarray(out["Adot"]).ravel() + np.asarray(out["Mdot"]).ravel()

    steady = heat(gait2d, a)
    alternating = (heat(gait2d, low) + heat(gait2d, high)) / 2
    assert alternating.sum() < 0.95 * steady.sum()
    # driven by the activation: the same heat whatever the excitation, and the default's at e = a
    for e in (low, high):
        np.testing.assert_allclose(heat(by_activation, e), steady, rtol=1e-12)


def test_metabolic_drive_is_checked() -> None:
    from paretogait.errors import InputError

    with pytest.raises(InputError, match="metabolic_drive"):
        Gait2D(metabolic_drive="emg").parameters()


def test_signals_function_matches_declared_signals(model: Gait2D, view) -> None:
    declared = model.signals()
    required = {"q", "qdot", "qddot", "a", "e", "adot", "a_torque", "a_arms", "F_muscle", "tau",
                "tau_passive", "grf_r", "grf_l", "edot"}
    assert required <= set(declared)
    f = view.signals
    assert set(f.name_out()) == set(declared)
    for name in f.name_out():
        assert f.size1_out(name) == declared[name].size, name
    assert declared["a_arms"].labels == ("arm_flex_r", "arm_flex_l")
    # one call on 50 collocation points through map
    n = 50
    args = [np.zeros((f.size1_in(i), n)) for i in range(f.n_in())]
    args[0][1, :] = 0.95
    out = f.map(n)(*args)
    assert all(np.all(np.isfinite(np.asarray(o))) for o in out)


def test_reference_maps(model: Gait2D) -> None:
    maps = model.reference_maps()
    sig = model.signals()
    for r in maps.values():
        assert r.channel in sig[r.signal].labels
    assert maps["knee_angle"].scale == pytest.approx(np.pi / 180)
    assert maps["grf_vertical"].scale == pytest.approx(75.0 * 9.81)
    assert maps["ankle_moment"].scale == pytest.approx(75.0)


def test_dynamics_residual_is_inverse_dynamics_minus_joint_torques(model: Gait2D, view) -> None:
    Q, Qd, Qdd = _random_states(model, 3, seed=8)
    a = np.full(view.nm, 0.2)
    at = np.array([0.1, -0.2, 0.3])
    for q, qd, qdd in zip(Q, Qd, Qdd):
        f = view.contact(q, qd)[0]
        s = _s(view, q, qd, a)
        tau_id = np.asarray(view.inverse_dynamics(q, qd, qdd, f)).ravel()
        tau = np.asarray(view.joint_torques(q=q, qdot=qd, a=a, a_torque=at, s=s)["tau"]).ravel()
        res = view.dynamics_residual(q=q, qdot=qd, qddot=qdd, a=a, a_torque=at, s=s)["residual"]
        np.testing.assert_allclose(np.asarray(res).ravel(), tau_id - tau, rtol=1e-10, atol=1e-8)


def test_plugin_rules(model: Gait2D) -> None:
    model.casadi_view()
    clone = pickle.loads(pickle.dumps(model))
    assert not hasattr(clone, "casadi_view_")
    assert clone.get_params() == {
        "body_mass": 75.0, "height": 1.75, "parameter_file": None, "name_prefix": "", "toes": model.toes,
        "tendons": model.tendons,
        "contact": model.contact, "foot_flat_angle": model.foot_flat_angle, "knee_stop": model.knee_stop,
        "knee_stop_stiffness": None, "pelvis_tilt_range": None, "metabolic_drive": "excitation",
    }
    assert model.capabilities == frozenset({"casadi", "mujoco"})


def test_import_is_light() -> None:
    code = (
        "import sys; import paretogait_plugins.models.gait2d as g; "
        "g.Gait2D().signals(); "
        "print('casadi' in sys.modules, 'mujoco' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


# ------------------------------------------------------------- toes variant
@pytest.fixture(scope="module")
def toes() -> Gait2D:
    return Gait2D(toes=True)


def test_default_model_has_no_toes(gait2d) -> None:
    assert len(gait2d.coordinate_names()) == 12 and not gait2d.toes
    assert not any(b.name.startswith("toes") for b in gait2d.parameters().bodies)
    assert "subtree1" not in gait2d.mjcf() and 'body1="foot_r"' in gait2d.mjcf()


def test_toes_add_one_joint_segment_and_sphere_per_foot(gait2d, toes: Gait2D) -> None:
    c = toes.coordinate_names()
    assert c == gait2d.coordinate_names() + ["mtp_angle_r", "mtp_angle_l"]
    P = toes.parameters()
    assert P.body("toes_r").parent == "foot_r" and P.body("toes_r").coordinate == "mtp_angle_r"
    assert [s.name for s in P.spheres] == ["heel_r", "ball_r", "toe_r", "heel_l", "ball_l", "toe_l"]
    assert P.feet() == {"r": "foot_r", "l": "foot_l"}
    lay = toes.layout()
    assert [s.coordinates["mtp"] for s in lay.sides] == ["mtp_angle_r", "mtp_angle_l"]
    mir = toes.mirror
    assert c[mir.q_perm[c.index("mtp_angle_r")]] == "mtp_angle_l"
    assert 'subtree1="foot_r"' in toes.mjcf()
    # toe share of the foot mass: 2D_gait.osim toes / (talus + calcn + toes)
    foot = gait2d.parameters().body("foot_r").mass
    assert P.body("toes_r").mass == pytest.approx(foot * 0.17866389231100799 / 1.292220007822829)


def test_straight_toes_move_as_the_default_foot(gait2d, toes: Gait2D) -> None:
    """At q_mtp = 0 foot + toes have the default foot's mass, COM and inertia: same mass matrix and bias."""
    vd, vt = gait2d.casadi_view(), toes.casadi_view()
    Q, Qd, _ = _random_states(gait2d, 5, seed=11)
    for q, qd in zip(Q, Qd):
        qt, qdt = np.r_[q, 0.0, 0.0], np.r_[qd, 0.0, 0.0]
        np.testing.assert_allclose(np.asarray(vt.mass_matrix(qt))[:12, :12], np.asarray(vd.mass_matrix(q)),
                                   rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(np.asarray(vt.bias_forces(qt, qdt)).ravel()[:12],
                                   np.asarray(vd.bias_forces(q, qd)).ravel(), rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(np.asarray(vt.kinematics(qt)[0]), np.asarray(vd.kinematics(q)[0]), atol=1e-14)
    # bending the toes changes the dynamics (the joint is real)
    qt = np.r_[Q[0], 0.5, 0.0]
    assert not np.allclose(np.asarray(vt.mass_matrix(qt))[:12, :12], np.asarray(vd.mass_matrix(Q[0])), rtol=1e-6)


def test_mtp_passive_torque_is_the_cited_spring_damper_and_limit(toes: Gait2D) -> None:
    view = toes.casadi_view()
    i = toes.coordinate_names().index("mtp_angle_r")
    for qm, qdm in ((0.0, 0.0), (0.3, 1.0), (0.8, -2.0), (1.1, 0.5)):
        q, qd = np.zeros(view.nq), np.zeros(view.nq)
        q[i], qd[i] = qm, qdm
        limit = -0.9 * np.exp(14.87 * (qm - 1.1345)) + 0.18 * np.exp(-70.08 * qm)
        expected = limit - 25.0 * qm - 2.0 * qdm
        assert float(view.passive_torques(q, qd)[i]) == pytest.approx(expected, rel=1e-12)
    # the MuJoCo view applies the same passive torque: the limit torque through qfrc_applied,
    # spring and damper as MuJoCo joint stiffness/damping (qfrc_passive)
    mv = toes.mujoco_view()
    q[i], qd[i] = 0.4, 0.7
    qfrc, _ = mv.applied_forces(mv.q_to_qpos(q), mv.qdot_to_qvel(qd), np.zeros(view.nm))
    d = mujoco.MjData(mv.model)
    d.qpos[:], d.qvel[:] = mv.q_to_qpos(q), mv.qdot_to_qvel(qd)
    mujoco.mj_forward(mv.model, d)
    passive = mv.qvel_to_qdot(d.qfrc_passive)[i]
    assert passive == pytest.approx(-25.0 * 0.4 - 2.0 * 0.7, rel=1e-12)
    assert mv.qvel_to_qdot(qfrc)[i] + passive == pytest.approx(float(view.passive_torques(q, qd)[i]), rel=1e-12)


def test_toes_forward_simulation_is_stable(toes: Gait2D) -> None:
    """A free fall onto the ground with relaxed muscles at 1 ms: no MuJoCo instability.

    With the MTP damping (2 N m s/rad) applied explicitly through qfrc_applied this blew up
    after 4 ms (toe inertia about the MTP joint 2.2e-4 kg m^2: dt d / I = 9 > 2)."""
    view = toes.casadi_view()
    sim = toes.mujoco_view().simulator()
    q = _rigid_standing_pose(toes, view)
    q[toes.coordinate_names().index("pelvis_ty")] += 0.02
    sim.reset(q)
    e = np.zeros(view.nm)
    for _ in range(300):
        sim.step(e, np.zeros(view.na))
    assert np.all(np.isfinite(sim.q)) and np.max(np.abs(sim.qdot)) < 50.0, sim.qdot
    assert sim.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0


def test_toe_contact_counts_in_the_foot_sensor(toes: Gait2D) -> None:
    view = toes.casadi_view()
    q0 = _rigid_standing_pose(toes, view)
    c = toes.coordinate_names()
    locked = {name: float(q0[i]) for i, name in enumerate(c) if not name.startswith("pelvis")}
    mv = toes.mujoco_view(locked=locked)
    m, d = mv.model, mujoco.MjData(mv.model)
    q = q0.copy()
    q[c.index("pelvis_tilt")] -= 0.15  # lean forward: the body stands on balls and toes
    d.qpos[:] = mv.q_to_qpos(q)
    for _ in range(int(0.5 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    cf = mv.contact_forces(d)
    assert cf["toe_r"][1] > 1.0, cf
    sensor = d.sensordata[mv.contact_sensors[0] : mv.contact_sensors[0] + 3]
    # the sensor gives the force in the world frame (MuJoCo z = our y)
    assert abs(sensor[2]) == pytest.approx(cf["grf_r"][1], rel=1e-6)


def test_bad_toes_setting_is_an_input_error() -> None:
    from paretogait.errors import InputError

    with pytest.raises(InputError, match="toes"):
        Gait2D(toes="yes").parameters()


def test_walking_toes_study_builds_the_toes_variant() -> None:
    from paretogait import load_study_file, paths
    from paretogait.runner import build_study

    built = build_study(load_study_file(paths.project_root() / "studies" / "walking_toes.toml"))
    assert built.model.toes is True and "mtp_angle_r" in built.model.coordinate_names()
