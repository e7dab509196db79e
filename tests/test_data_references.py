"""The reference data shipped in data/references/ and the studies that read them."""

from __future__ import annotations

import hashlib
import re
import tomllib
from pathlib import Path

import pytest

from paretogait import paths
from paretogait.reference import load_reference

REFS = paths.project_root() / "data" / "references"
STUDIES = sorted((paths.project_root() / "studies").glob("*.toml"))
TIDY = {
    "tidy_falisse2019.csv": "falisse2019",
    "tidy_hamner2013_2ms.csv": "hamner2013",
    "tidy_hamner2013_3ms.csv": "hamner2013",
    "tidy_hamner2013_4ms.csv": "hamner2013",
    "tidy_hamner2013_5ms.csv": "hamner2013",
}


def test_checksums_match_the_readme() -> None:
    readme = (REFS / "README.md").read_text(encoding="utf-8")
    listed = dict(re.findall(r"\| `(tidy_[a-z0-9_]+\.csv)` \| `([0-9a-f]{64})` \|", readme))
    assert set(listed) == set(TIDY)
    for name, digest in listed.items():
        assert hashlib.sha256((REFS / name).read_bytes()).hexdigest() == digest, name


@pytest.mark.parametrize("name", sorted(TIDY))
def test_byte_identical_to_the_collection(name: str) -> None:
    from paretogait.testing import shared_data_or_skip

    source = shared_data_or_skip() / TIDY[name] / name
    assert (REFS / name).read_bytes() == source.read_bytes()


@pytest.mark.parametrize("name", sorted(TIDY))
def test_loads(name: str) -> None:
    ref = load_reference(REFS / name)
    assert {"hip_flexion", "knee_angle", "ankle_angle", "grf_vertical", "grf_ap"} <= set(ref.names)


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_shipped_studies_need_nothing_outside_the_clone(path: Path) -> None:
    spec = tomllib.loads(path.read_text(encoding="utf-8"))
    text = path.read_text(encoding="utf-8")
    assert "{shared_data}" not in text
    ref = spec.get("reference")
    if ref is not None:
        assert ref["path"].startswith("{data}/references/")
        assert (REFS / ref["path"].removeprefix("{data}/references/")).is_file()
