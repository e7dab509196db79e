"""docs/tutorial_objective.md is executable: its code runs and its outputs are what it says.

Convention of the tutorial: a ``python`` block whose first line is
``# <name>.py`` is a file to save (written to a temporary folder on
``sys.path``); every other ``python`` block is run, in order, in one
namespace, and the ``text`` block right after it is its expected output.
``toml`` blocks are parsed and checked against the registry.
"""

from __future__ import annotations

import contextlib
import io
import re
import sys
import tomllib
from collections.abc import Iterator
from importlib import import_module
from pathlib import Path

import pytest

from paretogait import registry

TUTORIAL = Path(__file__).resolve().parents[2] / "docs" / "tutorial_objective.md"
FENCE = re.compile(r"^```(\w+)\n(.*?)^```\s*$", re.MULTILINE | re.DOTALL)
FILE_HEADER = re.compile(r"^# ([\w/]+\.py)\n")


def blocks() -> list[tuple[str, str]]:
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(TUTORIAL.read_text())]


@pytest.fixture
def sandbox(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[Path]:
    monkeypatch.syspath_prepend(str(tmp_path))
    before = set(sys.modules)
    try:
        yield tmp_path
    finally:
        registry.unregister_local()
        for name in set(sys.modules) - before:
            if name.startswith("my_gait_objectives"):
                del sys.modules[name]


def test_tutorial_has_the_expected_shape() -> None:
    kinds = [lang for lang, _ in blocks()]
    assert kinds.count("python") >= 4
    assert "toml" in kinds and "text" in kinds
    files = [code for lang, code in blocks() if lang == "python" and FILE_HEADER.match(code)]
    assert len(files) == 1
    assert len(files[0].strip().splitlines()) < 30  # "an objective in under 30 lines"


def test_tutorial_runs_and_prints_what_it_says(sandbox: Path) -> None:
    items = blocks()
    namespace: dict[str, object] = {"__name__": "tutorial"}
    checked_outputs = 0
    for i, (lang, code) in enumerate(items):
        if lang == "python":
            header = FILE_HEADER.match(code)
            if header:
                (sandbox / header.group(1)).write_text(code)
                continue
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                exec(compile(code, f"{TUTORIAL.name}[block {i}]", "exec"), namespace)  # noqa: S102 - runs the tutorial
            if i + 1 < len(items) and items[i + 1][0] == "text":
                assert out.getvalue() == items[i + 1][1], f"block {i} printed {out.getvalue()!r}"
                checked_outputs += 1
        elif lang == "text":
            assert i > 0 and items[i - 1][0] == "python", f"output block {i} follows no code"
        elif lang == "toml":
            check_toml(tomllib.loads(code))
    assert checked_outputs == sum(1 for lang, _ in items if lang == "text")
    # the values the prose states
    assert namespace["J"] == pytest.approx(0.5, rel=1e-12)
    cls = namespace["VerticalGrfSquared"]
    assert cls.kind == "integral" and cls.signals == ("grf_r", "grf_l")


def check_toml(doc: dict) -> None:
    """Entry-point tables must point at the tutorial class; study tables must build."""
    eps = doc.get("project", {}).get("entry-points", {}).get("paretogait.objectives")
    if eps is not None:
        for name, value in eps.items():
            module, attr = value.split(":")
            cls = getattr(import_module(module), attr)
            assert cls.__name__ == "VerticalGrfSquared", name
    for k, table in enumerate(doc.get("objectives", [])):
        params = {key: v for key, v in table.items() if key != "name"}
        obj = registry.create("objectives", table["name"], params, where=f"objectives[{k}]")
        assert obj.plugin_name == table["name"]
        assert obj.get_params() | params == obj.get_params()
