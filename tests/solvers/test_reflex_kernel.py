"""The compiled simulation loop (kernel.py) against the NumPy reference implementation."""

from __future__ import annotations

import numpy as np
import pytest

from paretogait_plugins.solvers.reflex import ReflexController, simulate
from paretogait_plugins.solvers.reflex.kernel import controller_arrays, controller_step
from paretogait_plugins.solvers.reflex.simulate import ReflexSimulation, default_initial_state


def test_controller_step_equals_reference_controller_on_random_sensor_streams(gait2d):
    rng = np.random.default_rng(3)
    ref = ReflexController.for_model(gait2d, timestep=0.001, target_speed=1.3)
    lo, hi = ref.space.lower, ref.space.upper
    x = lo + (hi - lo) * rng.random(len(lo))
    ref.set_params(x)
    C = controller_arrays(ref)
    nm, nq = ref.nm, len(ref.coordinate_names)
    e, et = np.zeros(nm), np.zeros(ref.na)
    states = set()
    for k in range(600):
        F = rng.random(nm) * 2000
        lM = 0.5 + rng.random(nm)
        q, qd = rng.normal(0, 0.5, nq), rng.normal(0, 2, nq)
        phase = (k // 40) % 4  # contact and ankle-COM distance that walk the FSM through its states
        grf = np.array([600.0 if phase < 2 else 0.0, 0.0 if phase < 2 else 600.0])
        d = np.array([(0.5, -0.5, -0.5, 0.5)[phase], (-0.5, 0.5, 0.5, -0.5)[phase]])
        e_ref, et_ref = ref.update(F, lM, q, qd, grf, d)
        controller_step(F, lM, q, qd, grf, d, C, e, et)
        np.testing.assert_allclose(e, e_ref, rtol=0, atol=1e-12)
        np.testing.assert_allclose(et, et_ref, rtol=0, atol=1e-12)
        assert tuple(C.fsm) == tuple(ref.state)
        states.add(int(ref.state[0]))
    assert states == {0, 1, 2, 3}


@pytest.mark.parametrize("timestep", [0.001, 0.002])
def test_compiled_engine_reproduces_python_engine(gait2d, timestep):
    """Same model, controller and initial state: the two loops agree to round-off over 0.6 s."""
    runs = {}
    for engine in ("python", "compiled"):
        rs = ReflexSimulation(gait2d, timestep=timestep, engine=engine)
        runs[engine], _ = simulate(gait2d, None, duration=0.6, simulation=rs)
    p, c = runs["python"], runs["compiled"]
    assert p.status == c.status and len(p.time) == len(c.time) > 0
    for name in ("q", "qdot", "a", "e", "e_torque", "grf_r", "grf_l"):
        np.testing.assert_allclose(getattr(c, name), getattr(p, name), rtol=1e-7, atol=1e-7, err_msg=name)
    np.testing.assert_allclose(c.F, p.F, rtol=1e-7, atol=1e-6)
    assert np.array_equal(c.fsm_state, p.fsm_state)
    assert c.grf_r[:, 1].max() > 100.0  # the contact sensors see the stance foot


def test_contact_sensors_equal_mj_contact_force_sum(gait2d):
    rs = ReflexSimulation(gait2d)
    st = default_initial_state(gait2d)
    sim = rs.sim
    sim.reset(st["q"], st["qdot"], st["a"], st["a_torque"])
    i = rs.view.model.sensor("grf_foot_r").id
    adr = int(rs.view.model.sensor_adr[i])
    grf = np.zeros((2, 2))
    seen = 0
    for k in range(400):
        sim.step(np.full(18, 0.1), np.zeros(3))
        rs.foot_grf(grf)
        s = sim.data.sensordata
        np.testing.assert_allclose([-s[adr], -s[adr + 2]], grf[0], atol=1e-9)
        np.testing.assert_allclose([-s[adr + 3], -s[adr + 5]], grf[1], atol=1e-9)
        seen += grf[:, 1].max() > 50.0
    assert seen > 100


def test_unknown_engine_is_a_clear_error(gait2d):
    with pytest.raises(ValueError, match="unknown simulation engine 'fast'"):
        ReflexSimulation(gait2d, engine="fast")
