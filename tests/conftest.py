"""Shared fixtures: the gait2d models, study files written into a temporary folder, the toy study text
(its body, ``TOY_PROBLEM``, and the smallest study, ``TOY_STUDY``, are defined once in paretogait.testing.toy)."""

from __future__ import annotations

import os
import textwrap

# One BLAS/OpenMP thread, as the study runner gives its workers: on 2 cores,
# MUMPS and OpenBLAS threads only oversubscribe them (see paretogait.executors).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
# No persistent cache (and no background compiler) in tests, except where a
# test turns it on in a temporary folder (tests/solvers/test_collocation_nlp.py).
os.environ.setdefault("PARETOGAIT_CACHE", "off")
from pathlib import Path

import pytest

from paretogait.testing.toy import TOY_PROBLEM


@pytest.fixture(scope="session")
def gait2d():
    """The gait2d model at its reference subject (75 kg, 1.75 m), views cached for the session.

    Tests must not modify it (its views are shared); build a private ``Gait2D(...)`` to change one.
    """
    from paretogait_plugins.models.gait2d import Gait2D

    return Gait2D()


@pytest.fixture(scope="session")
def gait2d_subject():
    """gait2d scaled to the studies' subject (62 kg, 1.70 m, the mass of Moco's 2D_gait.osim)."""
    from paretogait_plugins.models.gait2d import Gait2D

    return Gait2D(body_mass=62.0, height=1.70)


@pytest.fixture
def write_study(tmp_path: Path):
    """Write a study file from TOML text (dedented) and return its path."""

    def _write(text: str, name: str = "study.toml") -> Path:
        p = tmp_path / name
        p.write_text(textwrap.dedent(text), encoding="utf-8")
        return p

    return _write


TOY_TWO = """
[study]
name = "toy2"
seed = 3
""" + TOY_PROBLEM + """
[solver]
name = "toy_analytic"
{solver_extra}

[search]
{search}

[executor]
kind = "{executor}"
"""


@pytest.fixture
def toy_two(write_study):
    """A two-anchor toy study; ``search`` and ``executor`` are TOML snippets."""

    def _make(search: str = 'name = "lattice"\ndivisions = 4', executor: str = "serial",
              solver_extra: str = "", extra: str = "") -> Path:
        text = TOY_TWO.format(search=search, executor=executor, solver_extra=solver_extra)
        return _write_text(write_study, text + extra)

    return _make


def _write_text(write_study, text: str) -> Path:
    return write_study(text)
