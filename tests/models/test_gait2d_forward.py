"""gait2d's compiled forward step (the CasADi view generated as C) against the CasADi view itself."""

from __future__ import annotations

import numpy as np
import pytest
from paretogait_plugins.models.gait2d import Gait2D


@pytest.fixture(scope="module", params=["rigid", "compliant"])
def model(request):
    return Gait2D(tendons=request.param)


def random_states(model, n, seed=0):
    P = model.parameters()
    rng = np.random.default_rng(seed)
    lo = np.array([P.ranges[c][0] if c in P.ranges else -0.5 for c in P.coordinates])
    hi = np.array([P.ranges[c][1] if c in P.ranges else 0.5 for c in P.coordinates])
    nm = len(P.muscles)
    for _ in range(n):
        yield lo + (hi - lo) * rng.random(len(lo)), rng.normal(0.0, 3.0, len(lo)), rng.random(nm), rng.random(nm)


def rel(x, ref):
    x, ref = np.asarray(x, dtype=float).ravel(), np.asarray(ref, dtype=float).ravel()
    return float(np.max(np.abs(x - ref)) / max(1.0, np.max(np.abs(ref))))


def assert_forward_step_is_the_casadi_view(model, n=200, seed=0):
    view = model.casadi_view()
    step = model.forward_step()
    worst = {"tau_applied": 0.0, "F": 0.0, "lMtilde": 0.0, "adot": 0.0, "sdot": 0.0}
    rng = np.random.default_rng(seed + 100)
    for q, qd, a, e in random_states(model, n, seed):
        # the muscle states (compliant tendons) off their equilibrium, so that they move
        s = np.asarray(view.muscle_state_initial(q=q, qdot=qd, a=a)["s"]).ravel() * rng.uniform(0.5, 1.5)
        got = step.forces(q=q, qdot=qd, a=a, s=s)
        ff = view.forward_forces(q=q, qdot=qd, a=a, s=s)
        mf = view.muscle_forces(q=q, qdot=qd, a=a, s=s, sdot=np.zeros(s.size))
        sd = step.muscle_state(q=q, qdot=qd, a=a, s=s, dt=0.002)["sdot"]
        worst["sdot"] = max(worst["sdot"], rel(sd, view.muscle_state_step(q=q, qdot=qd, a=a, s=s, dt=0.002)["sdot"])
                            if s.size else 0.0)
        worst["tau_applied"] = max(worst["tau_applied"], rel(got["tau_applied"], ff["tau_applied"]))
        worst["F"] = max(worst["F"], rel(got["F"], ff["F"]))
        worst["lMtilde"] = max(worst["lMtilde"], rel(got["lMtilde"], mf["lMtilde"]))
        adot = step.activation(e=e, a=a)["adot"]
        worst["adot"] = max(worst["adot"], rel(adot, view.activation_dynamics(e=e, a=a)["adot"]))
    assert all(v < 1e-9 for v in worst.values()), worst
    return worst


def test_forward_step_equals_the_casadi_view_over_the_joint_ranges(model):
    worst = assert_forward_step_is_the_casadi_view(model)
    print(f"\nworst relative difference over 200 random states: {worst}")


def test_a_changed_muscle_parameter_reaches_the_forward_step_with_no_second_edit(model, tmp_path):
    """Another subject (forces scale with body mass) and a parameter file with one muscle changed."""
    heavy = Gait2D(body_mass=90.0, tendons=model.tendons)
    assert heavy.forward_step().forces.path != model.forward_step().forces.path  # a new cache entry
    assert_forward_step_is_the_casadi_view(heavy, n=20, seed=1)
    text = model.parameter_path().read_text()
    i = text.index("max_isometric_force")
    j = text.index("\n", i)
    key, value = text[i:j].split("=")
    edited = tmp_path / "parameters.toml"
    edited.write_text(text[:i] + f"{key}= {float(value) * 1.5}" + text[j:])
    other = Gait2D(parameter_file=str(edited), tendons=model.tendons)
    assert other.parameters().muscles[0].max_isometric_force != model.parameters().muscles[0].max_isometric_force
    q, qd, a, _ = next(random_states(model, 1, seed=2))
    s = np.asarray(model.casadi_view().muscle_state_initial(q=q, qdot=qd, a=a)["s"]).ravel()
    # compliant tendons: F = F_max F~T, so a 1.5 x F_max shows at the same normalised tendon force
    assert rel(other.forward_step().forces(q=q, qdot=qd, a=a, s=s)["F"],
               model.forward_step().forces(q=q, qdot=qd, a=a, s=s)["F"]) > 1e-3
    assert_forward_step_is_the_casadi_view(other, n=20, seed=3)
