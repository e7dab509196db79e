"""Shared fixtures: study files written into a temporary folder."""

from __future__ import annotations

import os
import textwrap

# One BLAS/OpenMP thread, as the study runner gives its workers: on 2 cores,
# MUMPS and OpenBLAS threads only oversubscribe them (see paretogait.executors).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
from pathlib import Path

import pytest


@pytest.fixture(autouse=True)
def _private_anchor_cache(tmp_path_factory, monkeypatch):
    """Every test gets an empty user anchor cache (see paretogait.anchors)."""
    monkeypatch.setenv("PARETOGAIT_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))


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

[model]
name = "toy_point"

[[objectives]]
name = "toy_distance"
anchor = [0.0, 0.0]

[[objectives]]
name = "toy_distance"
anchor = [1.0, 0.0]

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
