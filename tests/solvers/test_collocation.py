"""The collocation solver on gait2d: a real (coarse) solve and its checks."""

from __future__ import annotations

import numpy as np
import pytest
from paretogait_plugins.solvers.collocation.consistency import resimulate

from paretogait import registry
from paretogait.errors import InputError, ParetogaitError
from paretogait.interfaces import Normalization, Problem

pytestmark = pytest.mark.slow

N_COARSE = 25
SCHEME = "trapezoidal"


def _problem(objectives: list[str], scal: str = "weighted_sum", reference=None) -> Problem:
    model = registry.create("models", "gait2d", {"body_mass": 62.0, "height": 1.70})
    objs = [registry.create("objectives", n, {}) for n in objectives]
    for o in objs:
        o.check_model(model)
    return Problem(model, objs, registry.create("scalarizations", scal, {}),
                   Normalization.identity(len(objs)), token=f"test-{scal}-{'-'.join(objectives)}",
                   reference=reference)


@pytest.fixture(scope="module")
def falisse():
    from paretogait.reference import load_reference
    from paretogait.testing import shared_data_or_skip

    return load_reference(shared_data_or_skip() / "falisse2019" / "tidy_falisse2019.csv")


@pytest.fixture(scope="module")
def solved(falisse):
    # data-informed initial guess (Falisse et al. 2019 do the same): from the
    # standing guess the same problem converges too, but in minutes, not seconds
    solver = registry.create("solvers", "collocation", {
        "speed": 1.2, "mesh_intervals": N_COARSE, "duration": [0.4, 0.7], "guess": "reference",
        "scheme": SCHEME,
    })
    problem = _problem(["muscle_effort", "activation_rate"], reference=falisse)
    result = solver.solve(problem, [0.5, 0.5], normalize=False)
    return solver, problem, result


def test_coarse_walk_converges_with_a_full_record(solved) -> None:
    _solver, _problem, res = solved
    assert res.state == "COMPLETE", res.message
    assert res.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    traj = res.trajectory
    assert traj is not None and traj.time.shape == (N_COARSE + 1,)
    for name in ("q", "qdot", "qddot", "a", "e", "F_muscle", "grf_r", "grf_l", "tau", "edot"):
        assert name in traj.signals and name in traj.cycle
    assert traj.percent is not None and traj.percent.shape == (101,)
    T = res.info["half_cycle_duration"]
    assert 0.4 <= T <= 0.7
    assert traj.distance == pytest.approx(1.2 * T)
    assert set(res.solution) == {"V", "lam_g", "lam_x"}
    # the cycle starts at right heel strike: right foot loaded at 0 %, unloaded in swing
    fy = traj.channel("grf_r", "Fy", cycle=True)
    assert fy[1] > 20.0 and fy.min() < 20.0


def test_objectives_evaluate_the_same_on_the_record(solved) -> None:
    """One definition: the NLP's J equals the objectives evaluated numerically on the record."""
    _, problem, res = solved
    for obj, J in zip(problem.objectives, res.F):
        # the NLP integrates J as an extra state whose defects hold to IPOPT's
        # constraint tolerance (1e-4, scaled); the record integrates the same
        # integrands by the trapezoidal rule directly
        assert obj.evaluate(res.trajectory) == pytest.approx(J, rel=1e-3)


def test_forward_resimulation_reproduces_the_collocated_walk(solved) -> None:
    """Excitations integrated forward (CVODES, explicit dynamics) from the optimal state.

    Tolerances (measured on this problem with the contact stiffness of
    2026-12-13, 2 x Moco's: 1.34 deg one-step RMS; open loop 3.2 deg over the
    first quarter of the half cycle, 5.1 deg over the first half, 11 deg over
    all of it.  With Moco's stiffness: 0.73 deg one-step, 1.5 deg over the
    first half, about 9 deg over all of it):

    * restarted at every node, the error is the trapezoidal rule's local
      truncation error, third order in h ~ 20 ms, largest at the stiff
      heel-strike transients: 1.5 deg RMS over all joints and intervals;
    * run open loop from the optimal initial state, a walk is unstable, so
      any local error grows, and the faster the stiffer the contact; over the
      first quarter of the half cycle 4 deg RMS is accepted (the first half,
      3 deg, before the stiffness was doubled).  The drift is the
      instability of open-loop walking, not a transcription error, as the
      one-step check shows.
    """
    solver, problem, res = solved
    tr = solver.transcription(problem)
    parts = tr.unpack(res.solution["V"])
    X, U, T = parts["X"], parts["U"], float(parts["T"][0])
    model = problem.model
    nq = model.casadi_view().nq
    names = model.coordinate_names()
    joints = [i for i, n in enumerate(names) if n not in ("pelvis_tx", "pelvis_ty")]
    quarter = N_COARSE // 4 + 1

    def rms(A: np.ndarray, cols: int) -> float:
        return float(np.sqrt(np.mean((A[joints, :cols] - X[joints, :cols]) ** 2)))

    step = resimulate(model, X, U, T, restart=True)
    assert rms(step, N_COARSE + 1) < np.radians(1.5), np.degrees(rms(step, N_COARSE + 1))
    whole = resimulate(model, X, U, T, restart=False)
    assert rms(whole, quarter) < np.radians(4.0), np.degrees(rms(whole, quarter))
    # a wrong control (no excitation) does not reproduce it
    U_wrong = U.copy()
    U_wrong[nq:] = 0.01
    wrong = resimulate(model, X, U_wrong, T, restart=False)
    assert rms(wrong, quarter) > 2 * rms(whole, quarter)


def test_warm_start_after_a_change_of_weights_is_cheaper(solved) -> None:
    solver, problem, res = solved
    again = solver.solve(problem, [0.6, 0.4], warm_start=res, normalize=False)
    assert again.state == "COMPLETE", again.message
    assert again.iterations < res.iterations


def test_a_failed_warm_solve_is_retried_cold_from_its_point(solved, monkeypatch) -> None:
    solver, problem, res = solved
    ipopt, calls = solver._ipopt, []

    def warm_fails(built, tr, x0, p, w, n, *, multipliers=None, box=None):
        calls.append("warm" if multipliers is not None else "cold")
        if multipliers is not None:  # as a warm solve that crept to its iteration limit
            return {"sol": None, "V": x0, "f": float("nan"), "ok": False,
                    "status": "Maximum_Iterations_Exceeded", "iterations": 7, "t": 0.0}
        return ipopt(built, tr, x0, p, w, n, multipliers=multipliers, box=box)

    monkeypatch.setattr(solver, "_ipopt", warm_fails)
    again = solver.solve(problem, [0.6, 0.4], warm_start=res, normalize=False)
    assert calls == ["warm", "cold"]
    assert again.state == "COMPLETE", again.message
    assert again.info["cold_fallback"] == 1.0
    assert again.iterations > 7  # the failed warm solve's iterations are counted


def test_iteration_limit_gives_a_fail_record_not_an_exception() -> None:
    solver = registry.create("solvers", "collocation", {"mesh_intervals": 4, "max_iter": 2})
    res = solver.solve(_problem(["muscle_effort"]), [1.0], normalize=False)
    assert res.state == "FAIL"
    assert res.status == "Maximum_Iterations_Exceeded" and "IPOPT" in res.message


@pytest.mark.parametrize("settings,fragment", [
    ({"speed": 0.0}, "speed"),
    ({"speed": -1.3}, "speed"),
    ({"mesh_intervals": 1}, "mesh_intervals"),
    ({"duration": [0.6, 0.4]}, "duration"),
])
def test_bad_settings_are_named(settings, fragment) -> None:
    with pytest.raises(ParetogaitError, match=fragment):
        registry.create("solvers", "collocation", settings, where="solver")


def test_bad_weights_are_refused_before_building() -> None:
    solver = registry.create("solvers", "collocation", {"mesh_intervals": 4})
    problem = _problem(["muscle_effort", "activation_rate"])
    for w in ([1.0], [0.7, 0.7], [-0.5, 1.5]):
        with pytest.raises(InputError):
            solver.solve(problem, w)


def test_objective_without_a_model_signal_is_named() -> None:
    model = registry.create("models", "gait2d", {})
    obj = registry.create("objectives", "toy_distance", {"anchor": [0.0]})
    with pytest.raises(InputError, match="needs signal 'x'"):
        obj.check_model(model)


def test_mu_max_reaches_ipopt_and_is_validated() -> None:
    """``mu_max`` is IPOPT's option of that name (a misspelt option makes IPOPT fail with Invalid_Option)."""
    problem = _problem(["muscle_effort"])
    solver = registry.create("solvers", "collocation", {"mesh_intervals": 4, "mu_max": 0.1})
    assert solver._build(problem)["base"]["ipopt.mu_max"] == 0.1
    assert "ipopt.mu_max" not in registry.create("solvers", "collocation", {"mesh_intervals": 4})._build(
        problem)["base"]
    res = solver.solve(problem, [1.0], normalize=False)
    assert res.state == "COMPLETE", res.message
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ParetogaitError, match="mu_max"):
            registry.create("solvers", "collocation", {"mu_max": bad}, where="solver")


def test_hermite_simpson_ties_the_midpoint_excitations(falisse) -> None:
    """Hermite-Simpson's midpoint excitations are their nodes' mean (left free, a walking
    optimum alternates them between nodes and midpoints; docs/collocation.md)."""
    solver = registry.create("solvers", "collocation", {
        "speed": 1.2, "mesh_intervals": N_COARSE, "duration": [0.4, 0.7], "guess": "reference",
        "scheme": "hermite_simpson",
    })
    problem = _problem(["muscle_effort", "activation_rate"], reference=falisse)
    res = solver.solve(problem, [0.5, 0.5], normalize=False)
    assert res.state == "COMPLETE", res.message
    parts = solver.transcription(problem).unpack(res.solution["V"])
    lay = problem.model.layout()
    ie = slice(lay.nq, lay.nq + lay.nm + lay.na)
    mean = 0.5 * (parts["U"][ie, :-1] + parts["U"][ie, 1:])
    np.testing.assert_allclose(parts["Um"][ie], mean, atol=1e-9)
    # the accelerations at the midpoints stay free (the path constraints fix them)
    assert np.abs(parts["Um"][: lay.nq] - 0.5 * (parts["U"][: lay.nq, :-1] + parts["U"][: lay.nq, 1:])).max() > 1e-3
