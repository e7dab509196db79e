"""The block-structured NLP (nlp.py) and its persistent cache of compiled derivatives (cache.py).

The toy NLP has what the collocation NLP has: blocks that add to shared rows,
a block that lists a variable twice with its rows dropped, and a global part
with the objective.  Its derivatives must equal CasADi's own derivatives of
the same ``f`` and ``g``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

TOY = textwrap.dedent('''
    import numpy as np, casadi as ca
    from paretogait_plugins.solvers.collocation.nlp import BlockNLP

    def toy(scale=1.0):
        n, count = 7, 3
        nlp = BlockNLP(n_var=n, n_p=2)
        z = ca.SX.sym("z", 3)
        p = ca.SX.sym("p", 2)
        c = ca.vertcat(scale * z[0] * z[1] - p[0], ca.sin(z[2]) * z[0] ** 2, z[1] * z[2] * p[1])
        fun = ca.Function("toyblock", [z, p], [c], ["z", "p"], ["c"])
        rows = nlp.rows(4)
        var = np.array([[0, 1, 2], [2, 3, 4], [4, 5, 5]]).T  # block 2 lists variable 5 twice
        row = np.array([[rows[0], rows[1], rows[2]], [rows[2], rows[3], -1], [rows[3], -1, rows[0]]]).T
        nlp.add("toyblock", fun, var, row)
        V = ca.SX.sym("V", n)
        f = ca.sumsqr(V - p[1]) + V[6] * V[0] ** 3
        g = ca.vertcat(V[6] - V[1] ** 2, V[3] * V[4])
        nlp.add_global(V, p, f, g, nlp.rows(2))
        return nlp
''')


def _toy(scale: float = 1.0):
    ns: dict = {}
    exec(TOY, ns)  # noqa: S102 - the toy NLP is shared with the subprocess tests
    return ns["toy"](scale)


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("PARETOGAIT_CACHE_DIR", str(folder))
    monkeypatch.setenv("PARETOGAIT_CACHE_COMPILE", "wait")
    monkeypatch.setenv("PARETOGAIT_CACHE", "on")
    return folder


def _values(nlp_pair, seed: int = 0):
    import casadi as ca

    nlp, d = nlp_pair
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1, 1, nlp["x"].numel())
    p = rng.uniform(0.5, 1.5, nlp["p"].numel())
    lam = rng.standard_normal(nlp["g"].numel())
    g, J = d["jac_g"](x, p)
    H = d["hess_lag"](x, p, 0.7, lam)
    f, grad = d["grad_f"](x, p)
    return {"g": np.asarray(g).ravel(), "J": np.asarray(ca.densify(J)),
            "H": np.asarray(ca.densify(H)), "f": float(f), "grad": np.asarray(grad).ravel(),
            "x": x, "p": p, "lam": lam}


def test_block_derivatives_equal_casadis_of_the_same_nlp(monkeypatch) -> None:
    import casadi as ca

    monkeypatch.setenv("PARETOGAIT_CACHE", "off")
    pair = _toy().functions()
    nlp, _ = pair
    v = _values(pair)
    x, p = nlp["x"], nlp["p"]
    lam_g = ca.MX.sym("lam_g", nlp["g"].numel())
    ref = ca.Function("ref", [x, p, lam_g], [
        nlp["f"], ca.gradient(nlp["f"], x), nlp["g"], ca.jacobian(nlp["g"], x),
        ca.triu(ca.hessian(0.7 * nlp["f"] + ca.dot(lam_g, nlp["g"]), x)[0])])
    f, grad, g, J, H = ref(v["x"], v["p"], v["lam"])
    assert v["f"] == pytest.approx(float(f), rel=1e-12)
    np.testing.assert_allclose(v["grad"], np.asarray(grad).ravel(), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(v["g"], np.asarray(g).ravel(), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(v["J"], np.asarray(ca.densify(J)), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(v["H"], np.asarray(ca.densify(H)), rtol=1e-12, atol=1e-12)
    # the duplicated variable 5 of block 2 carries both of its Hessian entries
    assert v["H"][5, 5] != 0.0


needs_cc = pytest.mark.skipif(shutil.which(os.environ.get("CC", "gcc")) is None,
                              reason="no C compiler for the compiled-derivative cache")


def _in_subprocess(code: str, env: dict) -> str:
    script = TOY + textwrap.dedent(code)
    res = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True,
                         timeout=300, check=False)
    assert res.returncode == 0, res.stderr
    return res.stdout


@needs_cc
def test_a_second_process_loads_the_compiled_entry(cache_dir) -> None:
    nlp = _toy()
    first = _values(nlp.functions())
    assert nlp.sources["toyblock"] == "built"
    key = nlp.keys["toyblock"]
    files = sorted(p.name for p in (cache_dir / "collocation").iterdir() if p.is_file())
    assert files == [f"{key}.json", f"{key}.npz", f"{key}.so"]
    out = _in_subprocess('''
        import numpy as np
        nlp = toy()
        nlp.functions()
        print(nlp.sources["toyblock"], nlp.keys["toyblock"])
    ''', dict(os.environ))
    assert out.split() == ["cache", key]
    # and it evaluates the same in this process, from the cache
    again = _toy()
    second = _values(again.functions())
    assert again.sources["toyblock"] == "cache"
    for name in ("g", "J", "H", "grad"):
        np.testing.assert_allclose(second[name], first[name], rtol=1e-12, atol=1e-14)


@needs_cc
def test_a_changed_block_gets_its_own_entry(cache_dir) -> None:
    a, b = _toy(1.0), _toy(2.0)
    a.functions()
    b.functions()
    assert a.keys["toyblock"] != b.keys["toyblock"]
    assert b.sources["toyblock"] == "built"
    keys = {p.name.split(".")[0] for p in (cache_dir / "collocation").iterdir() if p.is_file()}
    assert keys == {a.keys["toyblock"], b.keys["toyblock"]}


@needs_cc
@pytest.mark.parametrize("suffix", ["so", "npz", "json"])
def test_a_truncated_entry_is_rebuilt_with_a_warning(cache_dir, suffix) -> None:
    nlp = _toy()
    good = _values(nlp.functions())
    path = cache_dir / "collocation" / f"{nlp.keys['toyblock']}.{suffix}"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    again = _toy()
    with pytest.warns(UserWarning, match=r"paretogait cache: ignoring .*rebuilding") as rec:
        values = _values(again.functions())
    assert len(rec) == 1 and "\n" not in str(rec[0].message), [str(r.message) for r in rec]
    assert again.sources["toyblock"] == "built"
    for name in ("g", "J", "H"):
        np.testing.assert_allclose(values[name], good[name], rtol=1e-12, atol=1e-14)
    # the rebuilt entry is whole again and is used without a warning
    third = _toy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        third.functions()
    assert third.sources["toyblock"] == "cache"


@needs_cc
def test_cache_cli_info_and_clear(cache_dir) -> None:
    from typer.testing import CliRunner

    from paretogait.cli.app import app

    _toy().functions()
    runner = CliRunner()
    res = runner.invoke(app, ["cache", "info"])
    assert res.exit_code == 0 and "entries  1" in res.output and str(cache_dir) in res.output
    res = runner.invoke(app, ["cache", "clear"])
    assert res.exit_code == 0 and "removed 3 files" in res.output
    assert not any(p.is_file() for p in cache_dir.rglob("*"))
    again = _toy()
    again.functions()
    assert again.sources["toyblock"] == "built"


def test_size_limit_evicts_the_least_recently_used_entries(tmp_path) -> None:
    from paretogait import diskcache

    folder = tmp_path / "c"
    sub = folder / "collocation"
    sub.mkdir(parents=True)
    for i, key in enumerate(["old", "mid", "new"]):
        for suffix in ("so", "npz"):
            p = sub / f"{key}.{suffix}"
            p.write_bytes(b"x" * 1000)
            os.utime(p, (1000 + i, 1000 + i))
    evicted = diskcache.enforce_limit(folder, limit=4500)
    assert evicted == ["old"]
    assert sorted(diskcache.entries(folder)) == ["mid", "new"]
    assert diskcache.enforce_limit(folder, limit=0) == ["mid", "new"]


def test_cache_folder_follows_the_environment(tmp_path, monkeypatch) -> None:
    from paretogait import diskcache

    monkeypatch.delenv("PARETOGAIT_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert diskcache.cache_dir() == tmp_path / "xdg" / "paretogait"
    monkeypatch.setenv("PARETOGAIT_CACHE_DIR", str(tmp_path / "mine"))
    assert diskcache.cache_dir() == tmp_path / "mine"
    monkeypatch.setenv("PARETOGAIT_CACHE", "off")
    assert not diskcache.enabled()


# ------------------------------------------------------------ the gait problem
def _node_key(body_mass: float = 62.0, objectives: tuple[str, ...] = ("muscle_effort",)) -> str:
    from paretogait import registry
    from paretogait.cache import clear_worker_cache
    from paretogait.interfaces import Normalization, Problem

    # the same token on purpose: the persistent key must not rely on it (the
    # in-process worker cache does, hence the clearing)
    clear_worker_cache()
    model = registry.create("models", "gait2d", {"body_mass": body_mass, "height": 1.70})
    objs = [registry.create("objectives", n, {}) for n in objectives]
    problem = Problem(model, objs, registry.create("scalarizations", "weighted_sum", {}),
                      Normalization.identity(len(objs)), token="same-token")
    solver = registry.create("solvers", "collocation", {"mesh_intervals": 2})
    return solver.transcription(problem).cache_keys["node"]


def test_a_changed_model_parameter_or_objective_changes_the_key(monkeypatch) -> None:
    monkeypatch.setenv("PARETOGAIT_CACHE", "off")
    base = _node_key()
    assert _node_key() == base  # deterministic: the same problem finds its entry
    assert _node_key(body_mass=70.0) != base
    assert _node_key(objectives=("muscle_effort", "activation_rate")) != base


@pytest.mark.slow
@needs_cc
def test_a_second_process_reuses_the_gait_entry(cache_dir) -> None:
    """The walking NLP: the second process derives nothing and gets the same derivatives."""
    code = '''
        import numpy as np, casadi as ca
        from paretogait import registry
        from paretogait.interfaces import Normalization, Problem
        model = registry.create("models", "gait2d", {"body_mass": 62.0, "height": 1.70})
        objs = [registry.create("objectives", "muscle_effort", {})]
        problem = Problem(model, objs, registry.create("scalarizations", "weighted_sum", {}),
                          Normalization.identity(1), token="cache-test")
        solver = registry.create("solvers", "collocation", {"mesh_intervals": 6})
        tr = solver.transcription(problem)
        X, U, T = solver.initial_guess(problem, tr, 0)
        p = np.array([1.0, 0.0, 1.0])
        x = tr.pack(X, U, T, p)
        lam = np.linspace(-1, 1, tr.lbg.size)
        H = tr.derivatives["hess_lag"](x, p, 1.0, lam)
        g, J = tr.derivatives["jac_g"](x, p)
        print(tr.sources["node"], repr(float(ca.norm_fro(H))), repr(float(ca.norm_fro(J))),
              repr(float(ca.norm_2(g))))
    '''
    env = dict(os.environ)
    first = _in_subprocess(code, env).split()
    second = _in_subprocess(code, env).split()
    assert first[0] == "built" and second[0] == "cache"
    np.testing.assert_allclose([float(v) for v in second[1:]], [float(v) for v in first[1:]],
                               rtol=1e-10)


def test_a_failing_compiler_leaves_no_entry_and_no_lock(cache_dir, monkeypatch) -> None:
    false = shutil.which("false")
    if false is None:
        pytest.skip("no `false` program")
    monkeypatch.setenv("CC", false)
    nlp = _toy()
    values = _values(nlp.functions())  # built and evaluated on the virtual machine
    assert nlp.sources["toyblock"] == "built" and np.isfinite(values["H"]).all()
    assert not [p for p in cache_dir.rglob("*") if p.is_file()]


@pytest.mark.slow
@needs_cc
def test_a_worker_switches_to_the_compiled_entry_once_it_appears(cache_dir, monkeypatch) -> None:
    """A process that built on the VM picks the compiled entry up at its next solve."""
    from paretogait import registry
    from paretogait.interfaces import Normalization, Problem

    monkeypatch.setenv("PARETOGAIT_CACHE_COMPILE", "off")
    model = registry.create("models", "gait2d", {"body_mass": 62.0, "height": 1.70})
    objs = [registry.create("objectives", "muscle_effort", {})]
    problem = Problem(model, objs, registry.create("scalarizations", "weighted_sum", {}),
                      Normalization.identity(1), token="upgrade-test")
    solver = registry.create("solvers", "collocation", {"mesh_intervals": 6, "max_iter": 3})
    first = solver.solve(problem, [1.0], normalize=False)
    built = solver._cached(problem)
    assert built["tr"].sources["node"] == "built"
    monkeypatch.setenv("PARETOGAIT_CACHE_COMPILE", "wait")
    solver._build(problem)  # another process's build: compiles the entry (not this worker's)
    assert solver._cached(problem)["tr"].sources["node"] == "built"
    second = solver.solve(problem, [1.0], normalize=False)
    assert solver._cached(problem)["tr"].sources["node"] == "cache"
    assert second.status == first.status and second.iterations == first.iterations
