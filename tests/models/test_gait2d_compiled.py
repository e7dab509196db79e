"""The compiled (Numba) gait2d muscle/passive forces against the CasADi view (an independent implementation)."""

from __future__ import annotations

import numpy as np
import pytest

from paretogait_plugins.models.gait2d.compiled import CompiledForces


@pytest.fixture(scope="module")
def model(gait2d):
    return gait2d


@pytest.fixture(scope="module")
def compiled(model):
    return CompiledForces(model.parameters())


def random_states(model, n, seed=0):
    P = model.parameters()
    rng = np.random.default_rng(seed)
    lo = np.array([P.ranges[c][0] if c in P.ranges else -0.5 for c in P.coordinates])
    hi = np.array([P.ranges[c][1] if c in P.ranges else 0.5 for c in P.coordinates])
    for _ in range(n):
        yield lo + (hi - lo) * rng.random(len(lo)), rng.normal(0.0, 3.0, len(lo)), rng.random(len(P.muscles))


def test_forces_match_casadi_over_the_joint_ranges(model, compiled):
    view = model.casadi_view()
    worst = np.zeros(3)
    for q, qd, a in random_states(model, 200):
        tau, F, lMt = compiled.forward_forces(q, qd, a)
        tau_c, F_c = (np.asarray(x).ravel() for x in view.forward_forces(q, qd, a))
        lMt_c = np.asarray(view.muscle_forces(q, qd, a)[1]).ravel()
        worst = np.maximum(
            worst,
            [
                np.max(np.abs(tau - tau_c)) / max(1.0, np.max(np.abs(tau_c))),
                np.max(np.abs(F - F_c)) / max(1.0, np.max(np.abs(F_c))),
                np.max(np.abs(lMt - lMt_c)),
            ],
        )
    assert np.all(worst < 1e-9), worst


def test_moment_arms_match_casadi_including_conditional_and_moving_points(model, compiled):
    view = model.casadi_view()
    P = model.parameters()
    assert any(m.conditional for m in P.muscles) and any(p.coordinate for m in P.muscles for p in m.path)
    for q, _, _ in random_states(model, 100, seed=1):
        lMT, R = compiled.geometry(q)
        lMT_c, R_c = (np.asarray(x) for x in view.muscle_geometry(q))
        np.testing.assert_allclose(lMT, lMT_c.ravel(), rtol=0, atol=1e-12)
        np.testing.assert_allclose(R, R_c, rtol=0, atol=1e-12)


def test_activation_step_matches_casadi_dynamics(model, compiled):
    view = model.casadi_view()
    rng = np.random.default_rng(2)
    e, a = rng.random(18), rng.random(18)
    dt = 0.002
    expected = a + dt * np.asarray(view.activation_dynamics(e, a)).ravel()
    np.testing.assert_allclose(compiled.activation_step(e, a, dt), expected, rtol=1e-13, atol=1e-15)
