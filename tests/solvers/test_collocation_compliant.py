"""Collocation with the model's extra muscle states: gait2d with compliant tendons (issue 11, item 4).

The solver sees the tendon forces only through the contract (``Layout.muscle_states``, the
CasADi view's ``muscle_state_residual`` and the mirror map's ``s``): they are states, their
rates controls, the Hill equilibrium a path constraint, periodic under the mirror.  The slow
test solves ``studies/walking_compliant.toml`` (``studies/walking_collocation.toml`` with
``tendons = "compliant"``) at the fixed anchors of ``test_gait_physiology.py``; its figures
are in docs/physiology.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("casadi")

from paretogait_plugins.models.gait2d import Gait2D

from paretogait import registry
from paretogait.interfaces import Normalization, Problem


def _problem(model) -> Problem:
    objs = [registry.create("objectives", n, {}) for n in ("muscle_effort", "activation_rate")]
    return Problem(model, objs, registry.create("scalarizations", "weighted_sum", {}),
                   Normalization.identity(2), token=f"compliant-{model.tendons}")


@pytest.fixture(scope="module")
def built():
    model = Gait2D(body_mass=62.0, height=1.70, tendons="compliant")
    solver = registry.create("solvers", "collocation", {"speed": 1.2, "mesh_intervals": 4})
    problem = _problem(model)
    return model, problem, solver, solver._build(problem)["tr"]


def test_tendon_forces_are_states_their_rates_controls_and_the_equilibrium_a_path_constraint(built) -> None:
    model, _, solver, tr = built
    lay = model.layout()
    rigid = solver._build(_problem(Gait2D(body_mass=62.0, height=1.70)))["tr"]
    assert tr.ns == lay.ns == 18 and rigid.ns == 0
    assert tr.nx == rigid.nx + 18 and tr.nu == rigid.nu + 18
    # one Hill residual per muscle at every node, 18 more defects per interval, 18 more symmetry rows
    N = tr.N
    assert tr.lbg.size - rigid.lbg.size == 18 * (N + 1) + 18 * N + 18  # path, defects, symmetry
    # bounds and scales of the layout (F~T in [0, 5]; dF~T/dt in [-100, 100] 1/s, scale 10)
    lo = tr.lbx[tr.index["X"]].reshape(tr.nx, N + 1, order="F")[-18:] * tr.x_scale[-18:, None]
    hi = tr.ubx[tr.index["U"]].reshape(tr.nu, N + 1, order="F")[-18:] * tr.u_scale[-18:, None]
    assert np.all(lo == 0.0) and np.allclose(hi, 100.0) and np.all(tr.u_scale[-18:] == 10.0)


def test_initial_guess_has_tendon_forces_in_equilibrium(built) -> None:
    model, problem, solver, tr = built
    X, U, _T = solver.initial_guess(problem, tr, seed=0)
    lay = model.layout()
    nq, nm, na = lay.nq, lay.nm, lay.na
    s = X[-18:]
    f = model.casadi_view().functions["muscle_state_initial"]
    for k in (0, tr.N):
        want = np.asarray(f(q=X[:nq, k], qdot=X[nq:2 * nq, k], a=X[2 * nq:2 * nq + nm, k])["s"]).ravel()
        np.testing.assert_allclose(s[:, k], np.clip(want, 0.0, 5.0), rtol=1e-12)
    assert U.shape[0] == nq + nm + na + 18


def test_periodicity_mirrors_the_tendon_forces(built) -> None:
    """A half cycle whose last tendon forces are not the mirrored first ones violates symmetry rows."""
    import casadi as ca

    model, problem, solver, tr = built
    X, U, T = solver.initial_guess(problem, tr, seed=0)
    p = np.r_[0.5, 0.5, 0.0, 0.0, 1.0, 1.0]
    g = ca.Function("g", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["g"]])
    mir = model.mirror
    X = X.copy()
    X[-18:, -1] = mir.apply("s", X[-18:, 0])
    g0 = np.asarray(g(tr.pack(X, U, T, p), p)).ravel()
    X2 = X.copy()
    i = model.muscle_names().index("soleus_r")
    X2[-18 + i, -1] += 0.1  # the last node's right soleus tendon force away from the first left one
    g1 = np.asarray(g(tr.pack(X2, U, T, p), p)).ravel()
    changed = np.flatnonzero(np.abs(g1 - g0) > 1e-12)
    N, nQ = tr.N, len(tr.integral)
    n_local = tr.nx * N + nQ * N + (tr.nq + 18) * (N + 1)  # trapezoidal defects, accumulators, path rows
    sym = changed[changed >= n_local]
    assert sym.size == 1  # one symmetry row sees it (the others: node N's defect and Hill residual)
    assert abs(g1[sym[0]] - g0[sym[0]]) == pytest.approx(0.1)  # F~T has scale 1


@pytest.mark.slow
def test_walking_with_compliant_tendons_converges_and_stretches_the_achilles_tendon() -> None:
    from paretogait_plugins.solvers.collocation.physiology import gait_figures, walking_checks
    from test_gait_physiology import NADIR, UTOPIA, solve_study

    model, res = solve_study("walking_compliant.toml", UTOPIA, NADIR)
    assert res.state == "COMPLETE", res.message
    assert model.tendons == "compliant"
    traj = res.trajectory
    s = traj.cycle["s"]
    soleus = model.layout().muscles.index("soleus_r")
    # push-off loads the Achilles tendon (measured 0.27 F_max at 32 % of the cycle: 4.7 % strain at kT 17.5)
    assert 0.15 < s[soleus].max() < 2.0, s[soleus].max()
    assert 25 <= int(np.argmax(s[soleus])) <= 60
    failed = [f"{what}: {value}" for what, ok, value in walking_checks(gait_figures(model, traj)) if not ok]
    print("walking checks not met:", failed)
    _resimulation_agrees(model, res)


def _resimulation_agrees(model, res) -> None:
    """An independent check of the implicit formulation: CVODES on the explicit dynamics
    (``muscle_state_dynamics``: the Hill equilibrium solved for the fibre velocity), restarted
    at every node with the optimal excitations, reproduces the collocated tendon forces.
    Measured: one-step RMS 0.0005 (max 0.008) in F~T, 0.04 deg in the joints; with wrong
    excitations (all 0.01) the tendon forces miss by 0.011 RMS."""
    from paretogait_plugins.solvers.collocation.consistency import resimulate
    from test_gait_physiology import NADIR, UTOPIA

    from paretogait.config import NormalizationSection, load_study_file
    from paretogait.runner import build_study

    spec = load_study_file(Path(__file__).resolve().parents[2] / "studies" / "walking_compliant.toml")
    norm = NormalizationSection(kind="fixed", utopia=list(UTOPIA), nadir=list(NADIR))
    built = build_study(spec.model_copy(update={"normalization": norm}))
    parts = built.solver.transcription(built.problem).unpack(res.solution["V"])  # the cached NLP's layout
    X, U, T = parts["X"], parts["U"], float(parts["T"][0])
    lay = model.layout()
    nq, nm, ns = lay.nq, lay.nm, lay.ns

    def tendon_rms(U_: np.ndarray) -> float:
        step = resimulate(model, X, U_, T, restart=True)
        return float(np.sqrt(np.mean((step[-ns:] - X[-ns:]) ** 2)))

    good = tendon_rms(U)
    wrong = U.copy()
    wrong[nq:nq + nm] = 0.01
    assert good < 0.002, good
    assert tendon_rms(wrong) > 5 * good
