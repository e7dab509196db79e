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


def _pushed_knee(model: Gait2D) -> float:
    """Right knee angle (deg) after an extension torque of 60 N m has pushed it for 0.3 s (settled).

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
    for _ in range(int(0.3 / mv.model.opt.timestep)):
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[mv.model.jnt_dofadr[jk]] = 60.0  # + = extension (OpenSim sign of the knee angle)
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
