"""The second model of the contract: ``tiny`` (planar biped, no arms, its own names).

It passes the conformance suite and runs through both solvers with no solver
change: a collocation walk converges, the reflex simulation runs and a reflex
solve (a short CMA-ES) returns a record.  Nothing gait2d-specific is left in
the solvers, or these would fail (other coordinate set and names, 10 muscles,
one torque actuator, no arms).
"""

from __future__ import annotations

import numpy as np
import pytest

from paretogait import registry
from paretogait.interfaces import GaitModel, Normalization, Problem
from paretogait.testing.conformance import ModelContract, check_contract


class TestTinyConformance(ModelContract):
    @pytest.fixture
    def plugin_cls(self):
        return registry.get("models", "tiny")


@pytest.fixture(scope="module")
def tiny():
    return registry.create("models", "tiny", {})


def _problem(model) -> Problem:
    objs = [registry.create("objectives", n, {}) for n in ("muscle_effort", "activation_rate")]
    return Problem(model, objs, registry.create("scalarizations", "weighted_sum", {}),
                   Normalization.identity(2), token="tiny-test")


def test_tiny_is_a_different_model(tiny) -> None:
    assert isinstance(tiny, GaitModel)
    check_contract(tiny)
    lay = tiny.layout()
    assert (lay.nq, lay.nm, lay.na) == (10, 10, 1)
    assert lay.base.forward == "base_x" and lay.joints == {"lumbar": "trunk"}
    # moment arms have the signs of the contract's roles (R = -dL/dq)
    R = np.asarray(tiny.casadi_view().functions["muscle_geometry"](q=np.zeros(lay.nq))["R"])
    col = {c: i for i, c in enumerate(lay.coordinate_names)}
    mus = {m: i for i, m in enumerate(lay.muscles)}
    assert R[mus["iliopsoas_r"], col["hip_r"]] > 0 > R[mus["gluteus_maximus_r"], col["hip_r"]]
    assert R[mus["vasti_r"], col["knee_r"]] > 0  # knee extension positive
    assert R[mus["tibialis_anterior_r"], col["ankle_r"]] > 0 > R[mus["soleus_r"], col["ankle_r"]]


def test_tiny_runs_through_the_reflex_simulation(tiny) -> None:
    from paretogait_plugins.solvers.reflex.simulate import simulate

    res, status = simulate(tiny, duration=1.0, timestep=0.002)
    assert res.time_reached > 0.2 and status in ("completed", "fall_trunk_angle", "fall_pelvis_height")
    assert res.q.shape[1] == 10 and np.all(np.isfinite(res.q))
    # the loop's forces and activations are this model's CasADi view's (its forward step)
    fns, n = tiny.casadi_view().functions, len(res.time)
    F = np.asarray(fns["muscle_forces"].map(n)(q=res.q.T, qdot=res.qdot.T, a=res.a.T)["F"]).T
    np.testing.assert_allclose(res.F, F, rtol=1e-9, atol=1e-9 * np.abs(F).max())
    adot = np.asarray(fns["activation_dynamics"].map(n - 1)(e=res.e[:-1].T, a=res.a[:-1].T)["adot"]).T
    np.testing.assert_allclose(res.a[1:], res.a[:-1] + 0.002 * adot, rtol=0, atol=1e-12)


def test_tiny_runs_through_the_reflex_solver(tiny) -> None:
    solver = registry.create("solvers", "reflex", {
        "speed": 1.2, "duration": 0.5, "generations": 1, "popsize": 4, "workers": 1, "executor": "serial"})
    res = solver.solve(_problem(tiny), [0.5, 0.5], normalize=False, seed=1)
    assert res.state in ("COMPLETE", "FAIL"), res.message
    assert "exception" not in (res.status or ""), res.message


@pytest.mark.slow
def test_tiny_walks_through_collocation(tiny) -> None:
    """A converged coarse walk (8 intervals, standing guess; 339 iterations, about 8 s unloaded)."""
    solver = registry.create("solvers", "collocation", {
        "speed": 1.2, "mesh_intervals": 8, "duration": [0.4, 0.7], "scheme": "trapezoidal"})
    res = solver.solve(_problem(tiny), [0.5, 0.5], normalize=False)
    assert res.state == "COMPLETE", res.message
    q = res.trajectory.cycle["q"]
    assert q.shape == (10, 101)
    x = res.trajectory.cycle["q"][0]
    assert x[-1] - x[0] == pytest.approx(2 * 1.2 * res.trajectory.time[-1], rel=1e-6)
