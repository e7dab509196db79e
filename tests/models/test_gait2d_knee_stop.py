"""gait2d's knee stop ([model] knee_stop): the knees' extension limit, the same in both views."""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from paretogait_plugins.models.gait2d import Gait2D

from paretogait.errors import InputError

KNEES = ("knee_angle_r", "knee_angle_l")


def _mj_range(model: Gait2D, joint: str) -> np.ndarray:
    mv = model.mujoco_view()
    j = mujoco.mj_name2id(mv.model, mujoco.mjtObj.mjOBJ_JOINT, joint)
    assert mv.model.jnt_limited[j]
    return np.asarray(mv.model.jnt_range[j])


def test_no_knee_stop_is_the_model_as_before() -> None:
    a, b = Gait2D(body_mass=62.0, height=1.70), Gait2D(body_mass=62.0, height=1.70, knee_stop=None)
    assert a.mjcf() == b.mjcf() and a.bounds() == b.bounds()
    assert a.bounds()["knee_angle_r"][1] == pytest.approx(0.1745)  # 2D_gait.osim's +10 deg


@pytest.mark.parametrize("toes", [False, True])
def test_the_knee_stop_is_the_upper_knee_bound_in_both_views(toes: bool) -> None:
    plain = Gait2D(body_mass=62.0, height=1.70, toes=toes)
    m = Gait2D(body_mass=62.0, height=1.70, toes=toes, knee_stop=-5.0)
    for c in KNEES:
        lo, hi = m.bounds()[c]
        assert hi == pytest.approx(math.radians(-5.0))
        assert lo == plain.bounds()[c][0]  # the flexion limit stays
        var = next(v for v in m.layout().coordinates if v.name == c)  # the layout the solvers read
        assert (var.lower, var.upper) == (lo, hi)
        np.testing.assert_allclose(_mj_range(m, c), [lo, hi])
    # nothing else changes: the other coordinates' ranges and the bodies
    assert {k: v for k, v in m.bounds().items() if k not in KNEES} == {
        k: v for k, v in plain.bounds().items() if k not in KNEES}
    assert m.parameters().bodies == plain.parameters().bodies


def _pushed_knee(model: Gait2D, torque: float = 60.0, seconds: float = 0.3, passive: bool = False) -> float:
    """Right knee angle (deg) after an extension ``torque`` (N m) has pushed it for ``seconds`` (settled).

    ``passive``: the model's own forces at zero activation (the muscles' passive forces and
    the passive joint torques, from the CasADi view's ``forward_forces``) act as well.

    The pelvis hangs still 1.5 m above the floor (its coordinates are held by the
    integration: their velocities are zeroed every step) so that only the leg moves.
    """
    mv = model.mujoco_view()
    d = mujoco.MjData(mv.model)
    lay = model.layout()
    q = np.zeros(lay.nq)
    q[lay.index(lay.base.vertical)] = 1.5
    q[lay.index("knee_angle_r")] = math.radians(-30.0)
    d.qpos[:] = mv.q_to_qpos(q)
    jk = mujoco.mj_name2id(mv.model, mujoco.mjtObj.mjOBJ_JOINT, "knee_angle_r")
    base = [mv.model.jnt_dofadr[mujoco.mj_name2id(mv.model, mujoco.mjtObj.mjOBJ_JOINT, c)]
            for c in (lay.base.forward, lay.base.vertical, lay.base.orientation)]
    qpos0 = d.qpos.copy()
    for _ in range(int(seconds / mv.model.opt.timestep)):
        if passive:
            mv.apply_forces(d, np.zeros(len(model.muscle_names())))
        else:
            d.qfrc_applied[:] = 0.0
        d.qfrc_applied[mv.model.jnt_dofadr[jk]] += torque  # + = extension (OpenSim sign of the knee angle)
        mujoco.mj_step(mv.model, d)
        d.qpos[base] = qpos0[base]
        d.qvel[base] = 0.0
    return math.degrees(float(d.qpos[mv.model.jnt_qposadr[jk]]))


def test_mujoco_holds_the_knee_at_its_stop() -> None:
    """Pushed into extension, the knee rests near 5 deg flexion with the stop, near +10 deg without.

    (The soft joint limit yields: 60 N m hold it about 1 deg past the stop; a shank swung into
    the stop overshoots it for a moment, as without the stop.)"""
    stop = _pushed_knee(Gait2D(body_mass=62.0, height=1.70, knee_stop=-5.0))
    plain = _pushed_knee(Gait2D(body_mass=62.0, height=1.70))
    assert -5.0 < stop < -3.0, stop
    assert 9.5 < plain < 12.0, plain


@pytest.mark.parametrize("bad", [float("nan"), 20.0, -45.0, "straight", True])
def test_a_bad_knee_stop_is_an_input_error(bad) -> None:
    with pytest.raises(InputError, match="knee_stop"):
        Gait2D(knee_stop=bad).parameters()


# ----------------------------------------------------- the stop as a limit torque
SCONE_STOP = 114.6  # N m/rad: SCONE H0918's CoordinateLimitForce, 2 N m/deg from 5 deg flexion


def _knee_passive(model: Gait2D, deg: float) -> float:
    """The right knee's passive torque (N m) at ``deg``, every other coordinate at 0, at rest."""
    lay = model.layout()
    q = np.zeros(lay.nq)
    q[lay.index("knee_angle_r")] = math.radians(deg)
    tau = model.casadi_view().functions["passive_torques"](q, np.zeros(lay.nq))
    return float(tau[lay.index("knee_angle_r")])


def test_a_stop_stiffness_makes_the_stop_a_limit_torque_and_keeps_the_range() -> None:
    bound = Gait2D(body_mass=62.0, height=1.70, knee_stop=-5.0)
    limit = Gait2D(body_mass=62.0, height=1.70, knee_stop=-5.0, knee_stop_stiffness=SCONE_STOP)
    plain = Gait2D(body_mass=62.0, height=1.70)
    assert limit.bounds() == plain.bounds()  # the file's range (+10 deg) in the collocation bounds
    for c in KNEES:
        np.testing.assert_allclose(_mj_range(limit, c), plain.bounds()[c])  # and as MuJoCo's limit
    for deg in (-3.0, 0.0, 4.0, 8.0):  # beyond the smoothing: -k (q - q_stop) on top of the knee's own
        extra = _knee_passive(limit, deg) - _knee_passive(bound, deg)
        assert extra == pytest.approx(-SCONE_STOP * math.radians(deg + 5.0), abs=0.1)
    for deg in (-7.0, -20.0, -60.0):  # flexed: (almost) nothing
        assert abs(_knee_passive(limit, deg) - _knee_passive(bound, deg)) < 0.1
    # the other joints' passive torques do not change
    lay = limit.layout()
    q = np.full(lay.nq, 0.3)
    q[lay.index("knee_angle_r")] = q[lay.index("knee_angle_l")] = -0.5
    t_limit = np.asarray(limit.casadi_view().functions["passive_torques"](q, q)).ravel()
    t_bound = np.asarray(bound.casadi_view().functions["passive_torques"](q, q)).ravel()
    knees = [lay.index(c) for c in KNEES]
    others = [i for i in range(lay.nq) if i not in knees]
    np.testing.assert_allclose(t_limit[others], t_bound[others], atol=1e-12)


def test_mujoco_rests_the_knee_where_the_limit_torque_balances_the_push() -> None:
    """The forward view applies the same limit torque: 15 N m of extension hold the knee where
    the CasADi view's knee torque at zero activation is -15 N m (about 2 deg of
    hyperextension); with the stop as a bound it rests at the stop."""
    from scipy.optimize import brentq

    model = Gait2D(body_mass=62.0, height=1.70, knee_stop=-5.0, knee_stop_stiffness=SCONE_STOP)
    lay, ff = model.layout(), model.casadi_view().functions["forward_forces"]
    nm = len(model.muscle_names())

    def knee_torque(deg: float) -> float:
        q = np.zeros(lay.nq)
        q[lay.index("knee_angle_r")] = math.radians(deg)
        out = ff(q=q, qdot=np.zeros(lay.nq), a=np.zeros(nm), s=np.zeros(0))
        return float(out["tau_applied"][lay.index("knee_angle_r")])

    expected = brentq(lambda deg: knee_torque(deg) + 15.0, -5.0, 10.0)
    assert 0.0 < expected < 5.0, expected
    rest = _pushed_knee(model, torque=15.0, seconds=1.0, passive=True)
    assert abs(rest - expected) < 0.5, (rest, expected)
    bound = _pushed_knee(Gait2D(body_mass=62.0, height=1.70, knee_stop=-5.0), torque=15.0, seconds=1.0,
                         passive=True)
    assert -5.5 < bound < -3.0, bound


@pytest.mark.parametrize("settings", [
    {"knee_stop_stiffness": 100.0},  # without knee_stop
    {"knee_stop": -5.0, "knee_stop_stiffness": -1.0},
    {"knee_stop": -5.0, "knee_stop_stiffness": float("nan")},
    {"knee_stop": -5.0, "knee_stop_stiffness": True},
    {"knee_stop": -5.0, "knee_stop_stiffness": "stiff"},
])
def test_a_bad_knee_stop_stiffness_is_an_input_error(settings) -> None:
    with pytest.raises(InputError, match="knee_stop_stiffness"):
        Gait2D(**settings).parameters()
