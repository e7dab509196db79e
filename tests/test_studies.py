"""Every study file shipped in studies/ parses and builds (no solving)."""

from __future__ import annotations

from pathlib import Path

import pytest

from paretogait import load_study_file, paths
from paretogait.runner import build_study
from paretogait.testing import shared_data_or_skip

STUDIES = sorted((paths.project_root() / "studies").glob("*.toml"))


def test_there_are_studies() -> None:
    names = {p.name for p in STUDIES}
    assert {"quickstart.toml", "walking_collocation.toml", "lattice_collocation.toml"} <= names


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_study_builds(path: Path) -> None:
    if "{shared_data}" in path.read_text():
        shared_data_or_skip()
    built = build_study(load_study_file(path))
    assert built.n_obj >= 1
    assert built.search.pending_ is None  # started, nothing asked yet
    for obj in built.objectives:
        obj.check_model(built.model)
