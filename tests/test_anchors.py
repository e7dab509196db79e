"""Anchors once per problem: reuse from the user cache or an earlier study file."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from paretogait import Study, open_study
from paretogait.errors import ConfigError


def _roles(log: Path) -> list[str]:
    return [line.split()[0] for line in log.read_text().splitlines()] if log.exists() else []


def test_second_study_of_the_same_problem_solves_no_anchor(toy_two, tmp_path: Path) -> None:
    log = tmp_path / "solves.log"
    first = toy_two(search='name = "lattice"\ndivisions = 2', solver_extra=f'log_path = "{log}"')
    s1 = Study.from_file(first, out=tmp_path / "a.h5").run(progress=False)
    assert s1.n_new_anchors == 2 and _roles(log).count("anchor") == 2
    st1 = open_study(tmp_path / "a.h5")
    assert st1.normalization_source == "solved"
    # a second study of the same lower-level problem, another search and seed
    log.unlink()
    second = toy_two(search='name = "fixed"\nweights = [[0.3, 0.7]]',
                     solver_extra=f'log_path = "{log}"')
    s2 = Study.from_file(second, out=tmp_path / "b.h5").run(progress=False)
    assert s2.n_anchors == 0 and s2.n_new_anchors == 0
    assert _roles(log) == ["search"]
    st2 = open_study(tmp_path / "b.h5")
    assert st2.normalization_source.startswith("cache:")
    np.testing.assert_array_equal(st2.normalization.utopia, st1.normalization.utopia)
    np.testing.assert_array_equal(st2.normalization.nadir, st1.normalization.nadir)


def test_cache_off_solves_the_anchors_again(toy_two, tmp_path: Path) -> None:
    log = tmp_path / "solves.log"
    first = toy_two(search='name = "lattice"\ndivisions = 2', solver_extra=f'log_path = "{log}"')
    Study.from_file(first, out=tmp_path / "a.h5").run(progress=False)
    log.unlink()
    again = toy_two(search='name = "lattice"\ndivisions = 2', solver_extra=f'log_path = "{log}"',
                    extra='[normalization]\nkind = "anchors"\ncache = false\n')
    Study.from_file(again, out=tmp_path / "b.h5").run(progress=False)
    assert _roles(log).count("anchor") == 2
    assert open_study(tmp_path / "b.h5").normalization_source == "solved"


def test_anchors_from_an_earlier_study_file(toy_two, tmp_path: Path, monkeypatch) -> None:
    log = tmp_path / "solves.log"
    first = toy_two(search='name = "lattice"\ndivisions = 2', solver_extra=f'log_path = "{log}"')
    Study.from_file(first, out=tmp_path / "a.h5").run(progress=False)
    monkeypatch.setenv("PARETOGAIT_CACHE_DIR", str(tmp_path / "empty_cache"))
    log.unlink()
    second = toy_two(search='name = "fixed"\nweights = [[0.3, 0.7]]',
                     solver_extra=f'log_path = "{log}"',
                     extra=f'[normalization]\nanchors_from = "{tmp_path / "a.h5"}"\n')
    Study.from_file(second, out=tmp_path / "b.h5").run(progress=False)
    assert _roles(log) == ["search"]
    assert open_study(tmp_path / "b.h5").normalization_source == f"study:{tmp_path / 'a.h5'}"


def test_anchors_from_another_problem_is_refused(toy_two, tmp_path: Path) -> None:
    first = toy_two(search='name = "lattice"\ndivisions = 2')
    Study.from_file(first, out=tmp_path / "a.h5").run(progress=False)
    other = toy_two(search='name = "fixed"\nweights = [[0.3, 0.7]]', solver_extra="tol = 1e-8",
                    extra=f'[normalization]\nanchors_from = "{tmp_path / "a.h5"}"\n')
    with pytest.raises(ConfigError, match="another lower-level problem"):
        Study.from_file(other, out=tmp_path / "b.h5")
    assert not (tmp_path / "b.h5").exists()
    proc = subprocess.run([sys.executable, "-m", "paretogait", "study", "run", str(other),
                           "--out", str(tmp_path / "b.h5")], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1
