"""gait2d's compliant tendons (``tendons = "compliant"``; De Groote et al. 2016, issue 11 item 4).

The tendon curve and its stiffness (kT 35, triceps surae 17.5 with PredSim's shift), the
stiff-tendon limit (the compliant force tends to the rigid one), the explicit forward
formulation against the implicit collocation residual, and the stability of the forward
simulation's muscle-state step at 2 ms.
"""

from __future__ import annotations

import numpy as np
import pytest

casadi = pytest.importorskip("casadi")

from paretogait_plugins.models.gait2d import Gait2D
from paretogait_plugins.models.gait2d import muscles as mus

from paretogait.errors import InputError


@pytest.fixture(scope="module")
def compliant() -> Gait2D:
    return Gait2D(body_mass=62.0, height=1.70, tendons="compliant")


def _states(model: Gait2D, n: int, seed: int):
    P = model.parameters()
    lo = np.array([P.ranges[c][0] for c in P.coordinates])
    hi = np.array([P.ranges[c][1] for c in P.coordinates])
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = rng.uniform(lo, hi)
        q[1] = 0.95
        yield q, rng.normal(0.0, 2.0, lo.size), rng.uniform(0.0, 1.0, len(P.muscles)) ** 2


@pytest.mark.parametrize(("kT", "strain"), [(35.0, 0.0474), (17.5, 0.0988)])
def test_tendon_force_is_one_at_the_stated_strain_and_the_shift_keeps_f_at_slack(kT, strain) -> None:
    """f_T = 1 at 4.7 % (kT 35) and 9.9 % (kT 17.5) strain; f_T(1) the same for both (getShift)."""
    shift = float(mus.tendon_shift(kT))
    assert float(mus.tendon_force_length(1.0 + strain, kT, shift)) == pytest.approx(1.0, abs=2e-3)
    assert float(mus.tendon_length(1.0, kT, shift)) - 1.0 == pytest.approx(strain, abs=1e-4)
    assert float(mus.tendon_force_length(1.0, kT, shift)) == pytest.approx(
        float(mus.tendon_force_length(1.0, 35.0, 0.0)), abs=1e-15)
    for f in (0.0, 0.3, 1.0, 2.5):  # the inverse curve is the inverse
        assert float(mus.tendon_force_length(mus.tendon_length(f, kT, shift), kT, shift)) == pytest.approx(f, abs=1e-12)


def test_triceps_surae_tendons_are_half_as_stiff(compliant: Gait2D) -> None:
    kT = {m.name: m.tendon_stiffness for m in compliant.parameters().muscles}
    for name, k in kT.items():
        want = 17.5 if name[:-2] in ("soleus", "gastrocnemius") else 35.0
        assert k == want, name
    assert all(m.tendon_stiffness == 35.0 for m in Gait2D().parameters().muscles)  # unused when rigid


def test_layout_declares_one_tendon_force_state_per_muscle(compliant: Gait2D) -> None:
    lay = compliant.layout()
    assert lay.ns == lay.nm == lay.nr == 18
    assert [v.name for v in lay.muscle_states] == [f"FTtilde_{m}" for m in lay.muscles]
    assert {(v.lower, v.upper) for v in lay.muscle_states} == {(0.0, 5.0)}
    assert {(v.lower, v.upper, v.scale) for v in lay.muscle_state_rates} == {(-100.0, 100.0, 10.0)}
    rigid = Gait2D().layout()
    assert rigid.ns == rigid.nr == 0 and "s" not in Gait2D().signals()
    assert compliant.signals()["s"].labels == tuple(v.name for v in lay.muscle_states)


def test_bad_tendons_setting_is_an_input_error() -> None:
    with pytest.raises(InputError, match="'tendons' parameter of gait2d must be one of"):
        Gait2D(tendons="elastic").parameters()


def test_with_a_stiff_tendon_the_compliant_force_approaches_the_rigid_one(tmp_path) -> None:
    """Static equilibrium (sdot = 0, qdot = 0): kT 3500 differs from rigid ten times less than kT 35."""
    text = Gait2D().parameter_path().read_text().replace("stiffness = 35.0", "stiffness = 3500.0")
    path = tmp_path / "stiff.toml"
    path.write_text(text.replace("stiffness_factor = { gastrocnemius = 0.5, soleus = 0.5 }", "stiffness_factor = {}"))
    rigid = Gait2D()
    models = {"35": Gait2D(tendons="compliant"), "3500": Gait2D(tendons="compliant", parameter_file=str(path))}
    assert {m.tendon_stiffness for m in models["3500"].parameters().muscles} == {3500.0}
    err = {k: [] for k in models}
    for q, _, a in _states(rigid, 20, seed=3):
        qd = np.zeros_like(q)
        Fr = np.asarray(rigid.casadi_view().muscle_forces(q=q, qdot=qd, a=a)["F"]).ravel()
        Fmax = rigid.max_muscle_forces()
        for k, m in models.items():
            v = m.casadi_view()
            s = np.asarray(v.muscle_state_initial(q=q, qdot=qd, a=a)["s"]).ravel()
            res = np.asarray(v.muscle_state_residual(q=q, qdot=qd, a=a, s=s, sdot=np.zeros(18))["residual"]).ravel()
            taut = s > 0  # a slack fibre (a f_L f_V + f_PE < 0) leaves the tendon at its bound 0: no push
            assert np.abs(res[taut]).max() < 1e-9  # s is the static equilibrium
            assert np.all(res[~taut] < 0) and np.all(Fr[~taut] < 0)
            Fc = np.asarray(v.muscle_forces(q=q, qdot=qd, a=a, s=s, sdot=np.zeros(18))["F"]).ravel()
            err[k].append((np.abs(Fc - Fr) / Fmax)[taut])
    worst = {k: float(np.max(np.concatenate(v))) for k, v in err.items()}
    assert worst["3500"] < 0.01, worst
    assert worst["3500"] < 0.1 * worst["35"], worst


def test_explicit_fibre_velocity_solves_the_implicit_residual(compliant: Gait2D) -> None:
    """The forward formulation (muscle_state_dynamics) zeroes the collocation residual, low activations included."""
    v = compliant.casadi_view()
    rng = np.random.default_rng(5)
    worst = 0.0
    for q, qd, a in _states(compliant, 100, seed=4):
        s0 = np.asarray(v.muscle_state_initial(q=q, qdot=qd, a=a)["s"]).ravel()
        s = np.clip(s0 * rng.uniform(0.7, 1.3, 18) + rng.uniform(0.0, 0.05, 18), 0.0, None)
        sdot = np.asarray(v.muscle_state_dynamics(q=q, qdot=qd, a=a, s=s)["sdot"]).ravel()
        res = np.asarray(v.muscle_state_residual(q=q, qdot=qd, a=a, s=s, sdot=sdot)["residual"]).ravel()
        worst = max(worst, float(np.abs(res).max()))
    assert worst < 1e-9, worst


def _isolated_step(v, q, qd, a, s, dt, n, explicit: bool) -> np.ndarray:
    out = [s]
    for _ in range(n):
        if explicit:
            rate = np.asarray(v.muscle_state_dynamics(q=q, qdot=qd, a=a, s=s)["sdot"]).ravel()
        else:
            rate = np.asarray(v.muscle_state_step(q=q, qdot=qd, a=a, s=s, dt=dt)["sdot"]).ravel()
        s = s + dt * rate
        out.append(s)
    return np.array(out)


def test_muscle_state_step_is_stable_at_2_ms_where_explicit_euler_is_not(compliant: Gait2D) -> None:
    """Fixed posture, nearly passive muscles (a = 0.01), tendon forces off equilibrium: the linearly
    implicit step settles at the static equilibrium; explicit Euler at 2 ms leaves the admissible range."""
    v = compliant.casadi_view()
    q, _, _ = next(_states(compliant, 1, seed=6))
    qd, a = np.zeros_like(q), np.full(18, 0.01)
    s_eq = np.asarray(v.muscle_state_initial(q=q, qdot=qd, a=a)["s"]).ravel()
    s0 = s_eq + 0.2
    stable = _isolated_step(v, q, qd, a, s0, 0.002, 300, explicit=False)
    assert np.all(np.isfinite(stable)) and stable.min() >= -1e-15
    np.testing.assert_allclose(stable[-1], s_eq, atol=1e-6)
    fine = _isolated_step(v, q, qd, a, s0, 2e-5, 2000, explicit=True)  # 40 ms by explicit Euler at 20 us
    coarse20 = stable[20]  # the 2 ms step at the same 40 ms
    np.testing.assert_allclose(coarse20, fine[-1], atol=0.02)
    with np.errstate(all="ignore"):
        euler = _isolated_step(v, q, qd, a, s0, 0.002, 50, explicit=True)
    assert not (np.all(np.isfinite(euler)) and euler.min() >= 0.0 and np.abs(euler[-1] - s_eq).max() < 1e-3)


def test_walking_compliant_study_builds_the_compliant_variant() -> None:
    from paretogait import load_study_file, paths
    from paretogait.runner import build_study

    built = build_study(load_study_file(paths.project_root() / "studies" / "walking_compliant.toml"))
    assert built.model.tendons == "compliant" and built.model.layout().ns == 18
    assert built.model.toes is False


def test_bad_tendons_in_a_study_file_is_refused_by_study_check(tmp_path) -> None:
    from paretogait import paths
    from paretogait.testing.cli import assert_user_error, invoke

    text = (paths.project_root() / "studies" / "walking_compliant.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('tendons = "compliant"', 'tendons = "elastic"'))
    assert_user_error(invoke("study", "check", str(bad)), "model.tendons", "'rigid' or 'compliant'", "elastic")
