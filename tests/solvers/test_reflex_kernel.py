"""The compiled simulation loop (kernel.py): the model's own forces, plain-Python debugging, sensors."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from paretogait_plugins.solvers.reflex import ReflexController, simulate
from paretogait_plugins.solvers.reflex.kernel import ControllerStepper
from paretogait_plugins.solvers.reflex.record import FastSignals
from paretogait_plugins.solvers.reflex.simulate import (
    ReflexSimulation,
    SimulationResult,
    default_initial_state,
)


@pytest.fixture(scope="module")
def walked(gait2d):
    res, _ = simulate(gait2d, None, duration=0.6, simulation=ReflexSimulation(gait2d, timestep=0.002))
    return res


def test_simulated_forces_and_activations_are_the_casadi_views(gait2d, walked):
    """Every recorded step: F from the CasADi view at (q, qdot, a); a_{k+1} = a_k + dt adot(e_k, a_k)."""
    res = walked
    assert res.status == "completed" and len(res.time) == 300
    view = gait2d.casadi_view()
    n = len(res.time)
    F = np.asarray(view.forward_forces.map(n)(q=res.q.T, qdot=res.qdot.T, a=res.a.T, s=np.zeros((0, n)))["F"]).T
    np.testing.assert_allclose(res.F, F, rtol=1e-9, atol=1e-9 * np.abs(F).max())
    adot = np.asarray(view.activation_dynamics.map(n - 1)(res.e[:-1].T, res.a[:-1].T)).T
    np.testing.assert_allclose(res.a[1:], res.a[:-1] + 0.002 * adot, rtol=0, atol=1e-12)
    assert np.ptp(res.F, axis=0).max() > 100.0 and res.grf_r[:, 1].max() > 100.0  # moving, in contact


def test_metabolic_rate_of_the_record_is_the_casadi_views(gait2d):
    """FastSignals (the CMA-ES loop's compiled signals) against ``metabolic`` at random states."""
    view = gait2d.casadi_view()
    P = gait2d.parameters()
    rng = np.random.default_rng(4)
    n, nq, nm, na = 40, view.nq, view.nm, view.na
    lo = np.array([P.ranges[c][0] for c in P.coordinates])
    hi = np.array([P.ranges[c][1] for c in P.coordinates])
    q = lo + (hi - lo) * rng.random((n, nq))
    qd, a, e = rng.normal(0, 2, (n, nq)), rng.random((n, nm)), rng.random((n, nm))
    z = np.zeros((n, 2))
    res = SimulationResult(time=np.arange(n) * 0.002, q=q, qdot=qd, a=a, e=e, a_torque=np.zeros((n, na)),
                           e_torque=np.zeros((n, na)), F=np.zeros((n, nm)), grf_r=z, grf_l=z,
                           fsm_state=np.zeros((n, 2), dtype=int), status="completed", time_reached=n * 0.002,
                           distance=0.0)
    got = FastSignals(gait2d, ("edot", "lMtilde", "q"))(res, np.arange(n))
    z0 = np.zeros((0, n))
    want = np.asarray(view.metabolic.map(n)(q=q.T, qdot=qd.T, a=a.T, e=e.T, s=z0, sdot=z0)["edot"])
    np.testing.assert_allclose(got["edot"], want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
    lM = np.asarray(view.muscle_forces.map(n)(q=q.T, qdot=qd.T, a=a.T, s=z0, sdot=z0)["lMtilde"])
    np.testing.assert_allclose(got["lMtilde"], lM, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(got["q"], q.T)


_PLAIN = """
import json, sys
import numpy as np
from paretogait_plugins.models.gait2d import Gait2D
from paretogait_plugins.solvers.reflex import simulate
res, status = simulate(Gait2D(), None, duration=0.1, timestep=0.002)
json.dump({"status": status, "q": res.q.tolist(), "a": res.a.tolist(), "e": res.e.tolist()}, sys.stdout)
"""


def test_kernel_runs_as_plain_python_with_the_same_result(gait2d, walked):
    """NUMBA_DISABLE_JIT=1: the same loop, controller and compiled forces, interpreted step by step."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", _PLAIN], env=env, capture_output=True, text=True, check=True,
                         timeout=300)
    plain = json.loads(out.stdout)
    assert plain["status"] == "completed"
    n = len(plain["q"])
    assert n == 50
    for k in ("q", "a", "e"):
        np.testing.assert_allclose(np.array(plain[k]), getattr(walked, k)[:n], rtol=1e-10, atol=1e-12, err_msg=k)


def test_controller_stepper_follows_the_kernel_run(gait2d, walked):
    """The Python-facing stepper and the simulation loop run the same controller_step on the same sensors."""
    res = walked
    ctrl = ReflexController.for_model(gait2d, timestep=0.002)
    st = ControllerStepper(ctrl)
    view = gait2d.casadi_view()
    n = len(res.time)
    z0 = np.zeros((0, n))
    lM = np.asarray(view.muscle_forces.map(n)(q=res.q.T, qdot=res.qdot.T, a=res.a.T, s=z0, sdot=z0)["lMtilde"]).T
    rs = ReflexSimulation(gait2d, timestep=0.002)
    m = rs.view.model
    import mujoco

    d = mujoco.MjData(m)
    for k in range(60):
        d.qpos[rs._qpos_idx] = res.q[k, rs._ours]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        dx = d.xpos[rs._foot, 0] - d.subtree_com[rs._root, 0]
        e, _ = st.update(res.F[k], lM[k], res.q[k], res.qdot[k], np.array([res.grf_r[k, 1], res.grf_l[k, 1]]), dx)
        np.testing.assert_allclose(e, res.e[k], rtol=0, atol=1e-9)
        assert tuple(st.state) == tuple(res.fsm_state[k])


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
