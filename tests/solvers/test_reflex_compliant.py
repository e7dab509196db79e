"""The reflex forward simulation of gait2d with compliant tendons (``tendons = "compliant"``, issue 11 item 4).

The compiled kernel advances the model's extra muscle states (the tendon forces) with the
model's own compiled ``muscle_state`` step, generically (the kernel names no state).  The
stored walking design was optimised for rigid tendons: with compliant tendons it is simulated
without a numerical failure but is not expected to walk (it falls after about 1 s).
"""

from __future__ import annotations

import numpy as np
import pytest
from paretogait_plugins.models.gait2d import Gait2D
from paretogait_plugins.solvers.reflex.fitness import Evaluator
from paretogait_plugins.solvers.reflex.record import trajectory_from_simulation

from paretogait import load_study_file, paths
from paretogait.interfaces import Problem
from paretogait.runner import build_study

ROOT = paths.project_root()


@pytest.fixture(scope="module")
def run():
    built = build_study(load_study_file(ROOT / "studies" / "walking_reflex.toml").with_solver_settings(
        initial=str(ROOT / "data" / "reflex" / "walking_1.3_shaped.json"), duration=1.0))
    solver, plain = built.solver, built.problem
    model = Gait2D(body_mass=plain.model.body_mass, height=plain.model.height, tendons="compliant")
    problem = Problem(model, plain.objectives, plain.scalarization, plain.normalization, token="compliant")
    ev = Evaluator(problem, solver.fitness_settings(), solver.design(model))
    return model, ev.simulate(solver.initial_design(plain.model))


def test_stored_walking_design_runs_with_compliant_tendons_without_nan(run) -> None:
    _model, res = run
    assert res.status not in ("numerical_nan", "numerical_warning", "error"), (res.status, res.message)
    assert res.time_reached >= 0.9, (res.status, res.message, res.time_reached)
    assert res.s.shape == (len(res.time), 18)
    for arr in (res.q, res.qdot, res.a, res.F, res.s, res.sdot):
        assert np.all(np.isfinite(arr))
    assert res.s.min() >= -1e-12 and res.s.max() < 5.0
    assert np.ptp(res.s, axis=0).max() > 0.1  # the tendons load and unload


def test_kernel_steps_the_tendon_forces_with_the_models_compiled_step(run) -> None:
    """F = F_max F~T at every step; s_{k+1} = s_k + dt sdot_k with sdot_k the CasADi view's muscle_state_step
    at the posture and activations of t_k+1 and the tendon forces of t_k."""
    model, res = run
    view = model.casadi_view()
    n, dt = len(res.time), 0.002
    F = np.asarray(view.forward_forces.map(n)(q=res.q.T, qdot=res.qdot.T, a=res.a.T, s=res.s.T)["F"]).T
    np.testing.assert_allclose(res.F, F, rtol=1e-9, atol=1e-9 * np.abs(F).max())
    np.testing.assert_allclose(res.F, res.s * model.max_muscle_forces(), rtol=1e-12)
    sd = np.asarray(view.muscle_state_step.map(n - 1)(q=res.q[1:].T, qdot=res.qdot[1:].T, a=res.a[1:].T,
                                                      s=res.s[:-1].T, dt=np.full((1, n - 1), dt))["sdot"]).T
    np.testing.assert_allclose(res.sdot[:-1], sd, rtol=1e-9, atol=1e-9 * np.abs(sd).max())
    np.testing.assert_allclose(res.s[1:], res.s[:-1] + dt * res.sdot[:-1], rtol=0, atol=1e-12)


def test_the_record_has_the_tendon_states_and_consistent_fibre_velocities(run) -> None:
    model, res = run
    traj, _ = trajectory_from_simulation(model, res, record_every=5)
    assert traj.signals["s"].shape[0] == 18 and traj.labels["s"] == tuple(model.layout().muscle_states[i].name
                                                                        for i in range(18))
    keep = np.unique(np.r_[np.arange(0, len(res.time), 5), len(res.time) - 1])  # the record's rows
    np.testing.assert_array_equal(traj.signals["s"], res.s[keep].T)
    # the implicit residual of the record's (s, sdot) is what the step's linearisation leaves: small
    view = model.casadi_view()
    r = np.asarray(view.muscle_state_residual.map(keep.size)(
        q=res.q[keep].T, qdot=res.qdot[keep].T, a=res.a[keep].T, s=res.s[keep].T, sdot=res.sdot[keep].T)["residual"])
    assert np.median(np.abs(r)) < 0.05, np.median(np.abs(r))


def test_compiled_signals_equal_the_casadi_path_with_tendon_states(run) -> None:
    """FastSignals (the CMA-ES loop's compiled signals) pass s and sdot like the CasADi path does."""
    from paretogait_plugins.solvers.reflex.record import FastSignals, _signals, signals_function

    model, res = run
    keep = np.arange(0, len(res.time), 7)
    fast = FastSignals(model, ("edot", "vM", "s"))(res, keep)

    full = _signals(model, res, keep, signals_function(model, ("edot", "vM", "s")))
    for name in ("edot", "vM", "s"):
        np.testing.assert_allclose(fast[name], full[name], rtol=1e-9, atol=1e-9 * np.abs(full[name]).max(), err_msg=name)
