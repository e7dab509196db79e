"""paretogait.codegen: CasADi Functions compiled to C, cached on disk, called by address."""

from __future__ import annotations

import os
import subprocess
import time
import warnings

import casadi as ca
import numpy as np
import pytest

from paretogait import codegen
from paretogait.codegen import CacheWarning, compile_function


def tiny(scale: float = 2.0) -> ca.Function:
    x, y = ca.SX.sym("x", 3), ca.SX.sym("y", 2, 2)
    return ca.Function("tiny", [x, y], [scale * ca.sin(x) * ca.sum1(x), ca.mtimes(y, y), ca.exp(x[0])],
                       ["x", "y"], ["s", "yy", "ex"])


def test_compiled_function_equals_casadi_with_named_flat_inputs_and_outputs(tmp_path):
    f = tiny()
    cf = compile_function(f, folder=tmp_path)
    assert cf.inputs == {"x": (0, (3, 1)), "y": (3, (2, 2))} and cf.n_out == 3 + 4 + 1
    x, y = np.array([0.1, -0.7, 2.0]), np.array([[1.0, 2.0], [3.0, -4.0]])
    got = cf(x=x, y=y)
    want = f(x=x, y=y)
    for k in ("s", "yy", "ex"):
        np.testing.assert_allclose(got[k], np.asarray(want[k], dtype=float).reshape(got[k].shape), rtol=1e-15)
    X = np.vstack([cf.flat_in(x=x * k, y=y) for k in range(4)])
    Y = cf.call_rows(X)
    np.testing.assert_array_equal(Y[2, :3], cf(x=2 * x, y=y)["s"])
    with pytest.raises(KeyError, match="missing inputs \\['y'\\]"):
        cf(x=x)
    with pytest.raises(ValueError, match="input 'y' needs 2x2 values"):
        cf(x=x, y=np.zeros(3))


def test_second_use_loads_the_cache_without_compiling(tmp_path, monkeypatch):
    first = compile_function(tiny(), folder=tmp_path)

    def no_compiler(*a, **k):
        raise AssertionError("the compiler ran although the cache holds the entry")

    monkeypatch.setattr(subprocess, "run", no_compiler)
    again = compile_function(tiny(), folder=tmp_path)
    assert again.path == first.path
    assert again(x=np.ones(3), y=np.eye(2))["ex"] == pytest.approx(np.e)


def test_a_changed_function_gets_a_new_entry(tmp_path):
    a = compile_function(tiny(2.0), folder=tmp_path)
    b = compile_function(tiny(3.0), folder=tmp_path)
    assert a.path != b.path
    assert b(x=np.ones(3), y=np.eye(2))["s"][0] == pytest.approx(1.5 * a(x=np.ones(3), y=np.eye(2))["s"][0])
    assert len(list(tmp_path.glob("tiny_*.so"))) == 2


def test_a_truncated_entry_is_rebuilt_with_a_one_line_warning(tmp_path):
    cf = compile_function(tiny(), folder=tmp_path)
    path = cf.path
    data = path.read_bytes()
    del cf
    cut = path.with_name("cut.tmp")  # a new file renamed over it: the loaded library stays mapped intact
    cut.write_bytes(data[: len(data) // 3])
    cut.replace(path)
    with pytest.warns(CacheWarning, match=r"^paretogait cache: ignoring tiny_\w+\.so \(truncated or altered") as rec:
        again = compile_function(tiny(), folder=tmp_path)
    assert len(rec) == 1 and "\n" not in str(rec[0].message)
    assert again.path == path and path.read_bytes() == data
    assert again(x=np.zeros(3), y=np.eye(2))["ex"] == pytest.approx(1.0)
    path.with_suffix(".json").write_text("{not json")
    with pytest.warns(CacheWarning, match="no readable metadata"):
        compile_function(tiny(), folder=tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        compile_function(tiny(), folder=tmp_path)  # healthy again: no warning


def test_compiler_failure_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "false")
    with pytest.raises(RuntimeError, match="compiling the CasADi function 'tiny' failed"):
        compile_function(tiny(), folder=tmp_path)
    monkeypatch.setenv("CC", "no-such-compiler-xyz")
    with pytest.raises(RuntimeError, match="no C compiler 'no-such-compiler-xyz'"):
        compile_function(tiny(), folder=tmp_path)


def test_cache_folder_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("PARETOGAIT_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert codegen.cache_dir() == tmp_path / "xdg" / "paretogait" / "codegen"
    monkeypatch.setenv("PARETOGAIT_CACHE_DIR", str(tmp_path / "own"))
    assert codegen.cache_dir() == tmp_path / "own" / "codegen"


def test_the_cache_size_limit_evicts_least_recently_used_entries_and_the_cache_can_be_cleared(tmp_path, monkeypatch):
    """Entries live in the one cache folder (paretogait.diskcache): its size limit and clear cover them."""
    from paretogait import diskcache

    monkeypatch.setenv("PARETOGAIT_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("PARETOGAIT_CACHE", "on")
    a = compile_function(tiny(1.0))
    b = compile_function(tiny(2.0))
    assert a.path.parent == tmp_path / "codegen" and b.path.parent == a.path.parent
    now = time.time()
    for p in a.path.parent.glob(a.path.stem + ".*"):
        os.utime(p, (now - 100, now - 100))
    for p in b.path.parent.glob(b.path.stem + ".*"):
        os.utime(p, (now - 50, now - 50))
    compile_function(tiny(1.0))  # loaded: becomes the most recent
    size = sum(f.stat().st_size for f in diskcache.entries(tmp_path)[a.path.stem])
    monkeypatch.setenv("PARETOGAIT_CACHE_MAX_MB", str(2.5 * size / 2**20))
    c = compile_function(tiny(3.0))  # a third entry: over the limit, the least recent (scale 2) goes
    libs = sorted(p.name for p in (tmp_path / "codegen").glob("tiny_*.so"))
    assert libs == sorted([a.path.name, c.path.name])
    assert sorted(diskcache.entries(tmp_path)) == sorted([a.path.stem, c.path.stem])
    assert codegen.clear_cache() == 2
    assert not list((tmp_path / "codegen").glob("tiny_*"))


def test_an_unwritable_cache_folder_falls_back_with_a_warning(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setattr(codegen.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    with pytest.warns(CacheWarning, match="is not writable; using"):
        cf = compile_function(tiny(), folder=blocker / "cache")
    assert cf.path.parent.parent == tmp_path / "tmp"
    assert cf(x=np.zeros(3), y=np.eye(2))["ex"] == pytest.approx(1.0)
