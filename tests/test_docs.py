"""The reference docs stay true to the code: every test fails when they drift.

* docs/study_files.md: its example study files parse and build; every key of
  the study-file schema is documented in its section, with the right default
  and allowed values; its example error messages are what the CLI prints.
* docs/storage.md: every root attribute, column and dataset of a fresh study
  file is documented with its dtype, and nothing else is; its h5py snippet
  reads a freshly run quick-start study exactly as paretogait does.
"""

from __future__ import annotations

import contextlib
import io
import re
import tomllib
import typing
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pytest
from pydantic import BaseModel
from typer.testing import CliRunner

from paretogait import Study
from paretogait.cli import app
from paretogait.config import (
    ExecutorSection,
    MetricSpec,
    NormalizationSection,
    PluginSpec,
    ReferenceSection,
    StorageSection,
    StudySection,
    StudySpec,
    parse_study,
)
from paretogait.runner import build_study
from paretogait.storage import StudyStore

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
QUICKSTART = ROOT / "studies" / "quickstart.toml"
#: The path in docs/storage.md's snippet that the tests replace by a real study file.
SNIPPET_PLACEHOLDER = '"out/quickstart.h5"'


def _read(name: str) -> str:
    return (DOCS / name).read_text(encoding="utf-8")


def _blocks(text: str, lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", text, flags=re.DOTALL | re.MULTILINE)


def _section(text: str, heading: str) -> str:
    """The text under a Markdown heading line (exact), up to the next heading of its level or above."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.strip() == heading:
            level = len(line) - len(line.lstrip("#"))
            out = []
            for nxt in lines[i + 1:]:
                m = re.match(r"^(#+) ", nxt)
                if m and len(m.group(1)) <= level:
                    break
                out.append(nxt)
            return "\n".join(out)
    raise AssertionError(f"heading {heading!r} not found")


def _table_rows(text: str) -> dict[str, list[str]]:
    """Rows of Markdown tables whose first cell is a `code` name: name -> the other cells."""
    rows: dict[str, list[str]] = {}
    for line in text.splitlines():
        m = re.match(r"^\|\s*`([^`]+)`\s*\|(.*)\|\s*$", line)
        if m:
            rows.setdefault(m.group(1), [c.strip() for c in m.group(2).split("|")])
    return rows


# ------------------------------------------------------------ study files
STUDY_DOC = "study_files.md"
_SECTION_HEADINGS: dict[str, type[BaseModel]] = {
    "### `[study]`": StudySection,
    "### `[model]`": PluginSpec,
    "### `[[objectives]]`": PluginSpec,
    "### `[scalarization]`": PluginSpec,
    "### `[solver]`": PluginSpec,
    "### `[search]`": PluginSpec,
    "### `[reference]`": ReferenceSection,
    "### `[normalization]`": NormalizationSection,
    "### `[executor]`": ExecutorSection,
    "### `[storage]`": StorageSection,
}
#: Defaults the docs state in words because the schema's sentinel means something else.
_DEFAULT_IN_WORDS = {("MetricSpec", "label"): "the metric's `name`"}


def _study_blocks() -> list[str]:
    blocks = _blocks(_read(STUDY_DOC), "toml")
    assert len(blocks) >= 3, "study_files.md: the example, a twin reference and a gait reference"
    return blocks


def test_annotated_example_is_complete_and_builds(tmp_path: Path) -> None:
    example = _study_blocks()[0]
    data = tomllib.loads(example)
    sections = set(StudySpec.model_fields) - {"base_dir", "source_text", "reference"}
    assert set(data) == sections, "the annotated example shows every section but [reference]"
    spec = parse_study(example, source="docs/study_files.md", base_dir=tmp_path)
    built = build_study(spec)
    assert built.n_obj == len(data["objectives"])
    assert spec.storage.path and not Path(spec.storage.path).is_absolute()


def test_twin_reference_example_builds(tmp_path: Path) -> None:
    from paretogait.testing.toy import ToyPointModel

    example, twin = _study_blocks()[:2]
    ref = tomllib.loads(twin)["reference"]
    percent = np.linspace(0.0, 100.0, 101)
    curve = ToyPointModel(dim=2).curve(np.array([0.3, 0.0]), percent)
    lines = ["quantity,unit,percent_gait_cycle,mean,sd"]
    for k in range(2):
        lines += [f"toy_x{k},1,{p:g},{curve[k, i]:.12g},0.1" for i, p in enumerate(percent)]
    (tmp_path / ref["path"]).write_text("\n".join(lines) + "\n", encoding="utf-8")
    spec = parse_study(example + "\n" + twin, base_dir=tmp_path)
    built = build_study(spec)
    assert built.metric_labels == [m.get("label", m["name"]) for m in ref["metrics"]]
    assert spec.reference is not None and spec.reference.penalty == ref["penalty"]


def test_gait_reference_example_parses() -> None:
    example, _, gait = _study_blocks()[:3]
    spec = parse_study(example + "\n" + gait)
    assert spec.reference is not None
    assert spec.reference.path.startswith("{data}/references/")  # shipped with the project
    labels = [m.label for m in spec.reference.metrics]
    assert labels == ["dev_ja", "dev_grf", "dev_tq"]
    path = spec.resolve(spec.reference.path)
    if path.is_file():  # the published data are optional; check the quantities when present
        from paretogait.reference import load_reference

        names = [q for m in spec.reference.metrics for q in m.params["quantities"]]
        load_reference(path, quantities=names)
    from paretogait_plugins.models.gait2d import Gait2D

    maps = Gait2D().reference_maps()
    for m in spec.reference.metrics:
        assert set(m.params["quantities"]) <= set(maps), "gait2d maps every quantity used"


def _literal_values(annotation: Any) -> list[Any]:
    if typing.get_origin(annotation) is typing.Literal:
        return list(typing.get_args(annotation))
    for arg in typing.get_args(annotation):
        vals = _literal_values(arg)
        if vals:
            return vals
    return []


def _check_table(model: type[BaseModel], rows: dict[str, list[str]], where: str,
                 name_default: str | None = None) -> None:
    for key, field in model.model_fields.items():
        assert key in rows, f"{where}: key {key!r} of {model.__name__} is not documented"
        type_cell, default_cell = rows[key][0], rows[key][1]
        for value in _literal_values(field.annotation):
            assert f'"{value}"' in type_cell, f"{where}.{key}: allowed value {value!r} missing"
        words = _DEFAULT_IN_WORDS.get((model.__name__, key))
        if key == "name" and name_default is not None:
            expected: Any = name_default
        elif words is not None:
            assert default_cell == words, (where, key, default_cell)
            continue
        elif field.is_required():
            assert default_cell == "required", f"{where}.{key}: documented default {default_cell!r}"
            continue
        elif field.default_factory is not None:
            expected = field.default_factory()
        else:
            expected = field.default
        if expected is None:
            assert default_cell.startswith("unset"), f"{where}.{key}: default is unset"
            continue
        m = re.fullmatch(r"`([^`]+)`", default_cell)
        assert m, f"{where}.{key}: default cell {default_cell!r} is not one TOML value in backticks"
        documented = tomllib.loads(f"v = {m.group(1)}")["v"]
        assert documented == expected and type(documented) is type(expected), (
            f"{where}.{key}: documented default {documented!r}, schema default {expected!r}"
        )


def test_every_key_of_the_schema_is_documented_with_its_default() -> None:
    doc = _read(STUDY_DOC)
    overview = _table_rows(_section(doc, "## Sections"))
    for key, field in StudySpec.model_fields.items():
        if key in ("base_dir", "source_text"):
            assert f"`{key}`" in _section(doc, "## Sections"), f"reserved key {key!r}"
            continue
        ann = field.annotation
        is_list = typing.get_origin(ann) is list
        heading = f"### `[[{key}]]`" if is_list else f"### `[{key}]`"
        table_key = heading[4:].strip("`")
        assert table_key in overview, f"section {key!r} missing from the overview table"
        required = overview[table_key][0]
        assert required.startswith("yes") == field.is_required(), (key, required)
        model = _SECTION_HEADINGS[heading]
        name_default = None
        if model is PluginSpec and not field.is_required():
            name_default = field.default_factory().name  # type: ignore[misc]
        _check_table(model, _table_rows(_section(doc, heading)), key, name_default)
    assert set(_SECTION_HEADINGS) == {
        f"### `[[{k}]]`" if typing.get_origin(f.annotation) is list else f"### `[{k}]`"
        for k, f in StudySpec.model_fields.items() if k not in ("base_dir", "source_text")
    }
    # the [[reference.metrics]] table sits in the [reference] section, after the first table
    ref = _section(doc, "### `[reference]`")
    metrics_table = ref.split("[[reference.metrics]]", 1)[1]
    _check_table(MetricSpec, _table_rows(metrics_table), "reference.metrics")


_BAD_FILES = {  # file name -> (line of quickstart.toml, its replacement)
    "typo.toml": ("divisions = 6", "divisons = 6"),
    "type.toml": ("divisions = 6", 'divisions = "six"'),
    "name.toml": ('name = "lattice"', 'name = "latice"'),
    "zero.toml": ("divisions = 6", "divisions = 0"),
    "sec.toml": ("seed = 1", "seed = 1\nseeds = 2"),
    "exe.toml": ('kind = "process"', 'kind = "cluster"'),
}


def test_example_error_messages_are_real(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    doc = _read(STUDY_DOC)
    shown = [b for b in _blocks(doc, "text") if "$ paretogait study run" in b]
    assert shown, "study_files.md shows example errors"
    lines = shown[0].splitlines()
    monkeypatch.chdir(tmp_path)
    source = QUICKSTART.read_text(encoding="utf-8")
    runner = CliRunner()
    seen = set()
    for i, line in enumerate(lines):
        m = re.match(r"^\$ paretogait study run (\S+) --out (\S+)", line)
        if not m:
            continue
        name, out = m.groups()
        old, new = _BAD_FILES[name]
        assert source.count(f"\n{old}\n") == 1, (name, old)
        Path(name).write_text(source.replace(f"\n{old}\n", f"\n{new}\n"), encoding="utf-8")
        result = runner.invoke(app, ["study", "run", name, "--out", out])
        assert result.exit_code == 2, result.output
        assert result.stderr.strip() == lines[i + 1], (name, result.stderr)
        assert not Path(out).exists()
        seen.add(name)
    assert seen == set(_BAD_FILES)


# ---------------------------------------------------------------- storage
STORAGE_DOC = "storage.md"


@pytest.fixture(scope="module")
def quickstart_h5(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("docs") / "quickstart.h5"
    Study.from_file(QUICKSTART, out=out).run(progress=False)
    return out


def _dtype_name(ds: h5py.Dataset) -> str:
    info = h5py.check_string_dtype(ds.dtype)
    if info is not None:
        assert info.length is not None, f"{ds.name} is a variable-length string"
        return f"{info.encoding}[{info.length}]"
    return str(ds.dtype)


def _code(cell: str) -> str:
    return cell.strip().strip("`")


def test_root_attributes_are_documented(quickstart_h5: Path) -> None:
    rows = _table_rows(_section(_read(STORAGE_DOC), "## Root attributes"))
    with h5py.File(quickstart_h5, "r") as f:
        attrs = dict(f.attrs)
    assert set(rows) == set(attrs), "root attributes in the file vs in docs/storage.md"
    assert rows["schema_version"][0] == "int64"
    assert f"`{attrs['schema_version']}`" in rows["schema_version"][1]
    assert f'`"{attrs["format"]}"`' in rows["format"][1]


def test_evaluation_columns_are_documented_with_dtype_and_shape(quickstart_h5: Path) -> None:
    rows = _table_rows(_section(_read(STORAGE_DOC), "## `/evaluations`"))
    with h5py.File(quickstart_h5, "r") as f:
        ev = f["evaluations"]
        assert set(rows) == set(ev), "columns in the file vs in docs/storage.md"
        for name, ds in ev.items():
            dtype, shape = _code(rows[name][0]), _code(rows[name][1])
            assert dtype == _dtype_name(ds), (name, dtype, _dtype_name(ds))
            expected = "(n,)" if ds.ndim == 1 else (
                "(n, n_dev)" if name == "deviations" else "(n, n_obj)")
            assert shape == expected, (name, shape)
            assert ds.maxshape[0] is None, name
        assert "`n_committed`" in _read(STORAGE_DOC) and "n_committed" in ev.attrs


def test_other_groups_are_documented(quickstart_h5: Path) -> None:
    doc = _read(STORAGE_DOC)
    index_rows = _table_rows(_section(doc, "## Ragged arrays: `/ragged` and `/ragged_index`"))
    norm = _section(doc, "## `/normalization`")
    pareto = _section(doc, "## `/pareto`")
    with h5py.File(quickstart_h5, "r") as f:
        assert set(f) == {"normalization", "evaluations", "ragged", "ragged_index", "pareto"}
        for name, ds in f["ragged_index"].items():
            assert _code(index_rows[name][0]) == _dtype_name(ds), name
        assert "n_committed" in f["ragged_index"].attrs
        for name in f["normalization"]:
            assert f"| dataset `{name}` | float64 `(n_obj,)` |" in norm, name
        assert set(f["normalization"].attrs) == {"kind", "source"}
        for attr in f["normalization"].attrs:
            assert f"| attribute `{attr}` |" in norm, attr
        for name in f["pareto"]:
            assert f"`/pareto/{name}`" in pareto, name
        groups = set(f["ragged"])
        assert groups == {"trajectory", "cycle", "solution", "info"}
        for group in groups:
            assert f"`/ragged/{group}/" in doc, group
        for fixed in ("trajectory/time", "cycle/percent"):
            assert f"`/ragged/{fixed}`" in doc and fixed in f["ragged"], fixed


def test_h5py_snippet_reads_a_fresh_quickstart_study(quickstart_h5: Path) -> None:
    snippets = [b for b in _blocks(_read(STORAGE_DOC), "python") if "import h5py" in b]
    assert len(snippets) == 1
    code = snippets[0]
    assert code.count(SNIPPET_PLACEHOLDER) == 1, "the snippet's path placeholder"
    assert not re.search(r"^\s*(from|import)\s+paretogait", code, flags=re.MULTILINE), "needs paretogait"
    code = code.replace(SNIPPET_PLACEHOLDER, repr(str(quickstart_h5)))
    ns: dict[str, Any] = {"__name__": "snippet"}
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        exec(compile(code, "docs/storage.md", "exec"), ns)  # noqa: S102 - runs the documented snippet
    assert printed.getvalue().strip()
    with StudyStore.open(quickstart_h5, "r") as store:
        cols = store.read_columns()
        traj = store.read_trajectory(ns["eval_id"])
    assert set(ns["table"]) == set(cols)
    for name, values in cols.items():
        got = ns["table"][name]
        if values.dtype == object:
            assert [str(x) for x in got] == list(values), name
        else:
            np.testing.assert_array_equal(got, values, err_msg=name)
    assert traj is not None
    np.testing.assert_array_equal(ns["time"], traj.time)
    assert set(ns["signals"]) == set(traj.signals)
    for name, arr in traj.signals.items():
        np.testing.assert_array_equal(ns["signals"][name], arr)
        assert tuple(ns["labels"][name]) == traj.labels[name]


def test_schema_error_messages_are_real(quickstart_h5: Path, tmp_path: Path,
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    import shutil

    blocks = [b for b in _blocks(_read(STORAGE_DOC), "text") if "uses storage schema" in b]
    assert len(blocks) == 1
    documented = blocks[0].strip().splitlines()
    monkeypatch.chdir(tmp_path)
    actual = []
    for version in (2, 0):
        shutil.copy(quickstart_h5, "S.h5")
        with h5py.File("S.h5", "a") as f:
            f.attrs["schema_version"] = version
        actual.append(_show_error())
    with h5py.File("S.h5", "w") as f:
        f.create_dataset("x", data=[1])
    actual.append(_show_error())
    Path("S.h5").write_text("not hdf5")
    actual.append(_show_error())
    shutil.copy(quickstart_h5, "S.h5")
    with h5py.File("S.h5", "a") as f:
        del f["ragged"]
    actual.append(_show_error())
    data = quickstart_h5.read_bytes()
    Path("S.h5").write_bytes(data[:4096])
    actual.append(_show_error().replace(f"says {len(data)}", "says 46286"))
    shutil.copy(quickstart_h5, "S.h5")
    with h5py.File("S.h5", "a") as f:
        f["evaluations"].attrs["n_committed"] = 99
    actual.append(_show_error().replace(
        f"holds {f_rows(quickstart_h5)}", "holds 31"))
    shutil.copy(quickstart_h5, "S.h5")
    with h5py.File("S.h5", "a") as f:
        f.attrs["schema_version"] = "one"
    actual.append(_show_error())
    assert actual == documented


def f_rows(path: Path) -> int:
    with h5py.File(path, "r") as f:
        return int(f["evaluations/eval_id"].shape[0])


def _show_error() -> str:
    result = CliRunner().invoke(app, ["study", "show", "S.h5"])
    assert result.exit_code == 2, result.output
    return result.stderr.strip()


def test_text_column_limits_match_the_store() -> None:
    from paretogait import storage

    doc = _read(STORAGE_DOC)
    for name, limit in storage._TEXT_BYTES.items():
        assert f"utf-8[{limit}]" in doc, name
