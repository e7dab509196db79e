"""The model contract (paretogait.interfaces): gait2d implements it, and the solvers use nothing else.

* every model with the contract passes :func:`check_contract` (layout invariants, the
  named CasADi Functions, the forward view's addresses, the mirror an involution);
* no solver module imports a model module or writes a coordinate, body, sphere,
  muscle or actuator name of gait2d (source scan);
* end to end: a gait2d variant whose every name carries a prefix gives the same
  collocation solve and the same reflex simulation as gait2d.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import paretogait_plugins.solvers as solvers_pkg
import pytest
from paretogait_plugins.models.gait2d import Gait2D

from paretogait import load_study_file, paths
from paretogait.interfaces import Normalization, Problem
from paretogait.runner import build_study
from paretogait.testing.conformance import check_contract

PREFIX = "zz_"
SOLVER_DIR = Path(solvers_pkg.__file__).parent
SOLVER_MODULES = sorted(p for p in SOLVER_DIR.rglob("*.py"))


def _gait2d_names() -> set[str]:
    P = Gait2D().parameters()
    names = set(P.coordinates) | {b.name for b in P.bodies} | {s.name for s in P.spheres}
    names |= {m.name for m in P.muscles} | {a.name for a in P.torque_actuators}
    return names


@pytest.fixture(
    scope="module",
    params=[("", False, "rigid"), (PREFIX, False, "rigid"), ("", True, "rigid"), (PREFIX, True, "rigid"),
            ("", False, "compliant"), (PREFIX, False, "compliant")],
    ids=["gait2d", "renamed", "toes", "renamed-toes", "compliant", "renamed-compliant"],
)
def model(request):
    prefix, toes, tendons = request.param
    return Gait2D(body_mass=62.0, height=1.70, name_prefix=prefix, toes=toes, tendons=tendons)


def test_gait2d_and_its_renamed_variant_fulfil_the_contract(model) -> None:
    check_contract(model)
    lay = model.layout()
    assert all(c.startswith(model.name_prefix) for c in lay.coordinate_names)
    assert lay.base.forward == f"{model.name_prefix}pelvis_tx"
    assert lay.weight == pytest.approx(62.0 * 9.81)


def test_bad_prefix_is_named() -> None:
    from paretogait.errors import InputError

    with pytest.raises(InputError, match="name_prefix"):
        Gait2D(name_prefix="a b").layout()


@pytest.mark.parametrize("tendons", ["rigid", "compliant"])
def test_renamed_variant_only_renames(tendons) -> None:
    a, b = Gait2D(name_prefix="", tendons=tendons), Gait2D(name_prefix=PREFIX, tendons=tendons)
    assert b.layout().coordinate_names == [PREFIX + c for c in a.layout().coordinate_names]
    assert list(b.layout().muscles) == [PREFIX + m for m in a.layout().muscles]
    assert b.mjcf() == a.mjcf().replace('name="', f'name="{PREFIX}').replace(
        f'name="{PREFIX}grf_', f'name="grf_{PREFIX}').replace('joint="', f'joint="{PREFIX}').replace(
        'body1="', f'body1="{PREFIX}').replace(f'name="{PREFIX}floor"', 'name="floor"')
    rng = np.random.default_rng(0)
    fa, fb = a.casadi_view().functions, b.casadi_view().functions
    lay = a.layout()
    args = {"q": rng.uniform(-0.3, 0.3, lay.nq), "qdot": rng.uniform(-1, 1, lay.nq),
            "qddot": rng.uniform(-5, 5, lay.nq), "a": rng.uniform(0.01, 1, lay.nm),
            "e": rng.uniform(0, 1, lay.nm), "a_torque": rng.uniform(-1, 1, lay.na),
            "e_torque": rng.uniform(-1, 1, lay.na), "s": rng.uniform(0.0, 1.0, lay.ns),
            "sdot": rng.uniform(-5, 5, lay.ns)}
    args["q"][1] = 0.9
    assert [v.name for v in b.layout().muscle_states] == [PREFIX + v.name for v in lay.muscle_states]
    for name in ("signals", "contact", "dynamics_residual", "kinematics", "muscle_state_residual",
                 "muscle_state_dynamics"):
        ins = {k: args[k] for k in fa[name].name_in()}
        ra, rb = fa[name](**ins), fb[name](**ins)
        for out in ra:
            np.testing.assert_array_equal(np.asarray(ra[out]), np.asarray(rb[out]), err_msg=f"{name}.{out}")


@pytest.mark.parametrize(
    "path",
    SOLVER_MODULES,
    ids=[p.relative_to(SOLVER_DIR).as_posix() for p in SOLVER_MODULES],
)
def test_solver_module_knows_no_model(path: Path) -> None:
    """No import of a model package; no gait2d name in any string (docstrings aside) or identifier."""
    tree = ast.parse(path.read_text())
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    names = _gait2d_names()
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and "models" in node.module.split("."):
            found.append(f"import from {node.module}")
        if isinstance(node, ast.Import):
            found += [f"import {a.name}" for a in node.names if "models" in a.name.split(".")]
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            tokens = set(re.split(r"[^A-Za-z0-9_]+", node.value))  # whole names, not parts of others
            found += [f"string {n!r}" for n in names & tokens]
        if isinstance(node, ast.Name) and node.id in names:
            found.append(f"identifier {node.id}")
    assert not found, f"{path.name} names the model: {sorted(set(found))}"


# ---------------------------------------------------------------- end to end
def _problem(model) -> Problem:
    from paretogait import registry

    objs = [registry.create("objectives", n, {}) for n in ("muscle_effort", "activation_rate")]
    return Problem(model, objs, registry.create("scalarizations", "weighted_sum", {}),
                   Normalization.identity(2), token=f"contract-{model.name_prefix}")


def test_renamed_variant_builds_the_same_collocation_nlp() -> None:
    """Same NLP: objective and constraints equal at a random point (mesh of 4 intervals)."""
    import casadi as ca

    from paretogait import registry

    out = []
    for prefix in ("", PREFIX):
        solver = registry.create("solvers", "collocation", {"speed": 1.2, "mesh_intervals": 4})
        built = solver._build(_problem(Gait2D(body_mass=62.0, height=1.70, name_prefix=prefix)))
        tr = built["tr"]
        f = ca.Function("fg", [tr.nlp["x"], tr.nlp["p"]], [tr.nlp["f"], tr.nlp["g"]])
        rng = np.random.default_rng(1)
        V, p = rng.uniform(0.1, 1.0, tr.n_var), np.r_[0.5, 0.5, 0.0, 0.0, 1.0, 1.0]
        out.append([np.asarray(v) for v in f(V, p)] + [tr.lbx, tr.ubx, tr.lbg, tr.ubg])
    for a, b in zip(*out):
        np.testing.assert_array_equal(a, b)


@pytest.mark.slow
def test_renamed_variant_gives_the_same_collocation_solve() -> None:
    """A converged coarse walk (8 intervals, standing guess: about 300 IPOPT iterations)."""
    from paretogait import registry

    res = []
    for prefix in ("", PREFIX):
        solver = registry.create("solvers", "collocation", {
            "speed": 1.2, "mesh_intervals": 8, "duration": [0.4, 0.7], "scheme": "trapezoidal"})
        res.append(solver.solve(_problem(Gait2D(body_mass=62.0, height=1.70, name_prefix=prefix)),
                                [0.5, 0.5], normalize=False))
    a, b = res
    assert a.state == b.state == "COMPLETE", (a.message, b.message)
    assert a.iterations == b.iterations
    np.testing.assert_allclose(b.F, a.F, rtol=1e-9, atol=0)
    np.testing.assert_allclose(b.trajectory.cycle["q"], a.trajectory.cycle["q"], rtol=0, atol=1e-9)
    assert b.trajectory.labels["q"] == tuple(PREFIX + c for c in a.trajectory.labels["q"])


def test_renamed_variant_gives_the_same_reflex_simulation() -> None:
    """The stored walking design, 3 s, through the study's evaluator: same motion, same score."""
    from paretogait_plugins.solvers.reflex.fitness import Evaluator

    root = paths.project_root()
    built = build_study(load_study_file(root / "studies" / "walking_reflex.toml").with_solver_settings(
        initial=str(root / "data" / "reflex" / "walking_1.3_shaped.json"), duration=3.0))
    solver, plain = built.solver, built.problem
    x = solver.initial_design(plain.model)
    settings = solver.fitness_settings()
    w = np.array([0.5, 0.5])
    runs = []
    for model in (plain.model, Gait2D(body_mass=62.0, height=1.70, name_prefix=PREFIX)):
        problem = Problem(model, plain.objectives, plain.scalarization, plain.normalization, token=model.name_prefix)
        design = solver.design(model)
        assert len(design) == len(x)
        ev = Evaluator(problem, settings, design)
        runs.append((ev.simulate(x), ev.score(x, w)))
    (ra, sa), (rb, sb) = runs
    assert ra.status == rb.status == "completed"
    np.testing.assert_array_equal(rb.q, ra.q)
    np.testing.assert_array_equal(rb.grf_r, ra.grf_r)
    np.testing.assert_array_equal(rb.F, ra.F)
    assert sb.fitness == sa.fitness and np.array_equal(sb.J, sa.J)
