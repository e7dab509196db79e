"""Study files: parsing the shipped example and every error path of the schema."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import ValidationError

from paretogait import paths
from paretogait.config import (
    ExecutorSection,
    NormalizationSection,
    StudySpec,
    expand_path,
    load_study_file,
    parse_study,
)
from paretogait.errors import ConfigError
from paretogait.testing.toy import TOY_STUDY

QUICKSTART = paths.project_root() / "studies" / "quickstart.toml"

MINIMAL = TOY_STUDY  # defined once, in paretogait.testing.toy


def config_error(text: str) -> str:
    """The message of the ConfigError that ``text`` raises (checked single-line)."""
    with pytest.raises(ConfigError) as info:
        parse_study(text, source="s.toml")
    msg = str(info.value)
    assert "\n" not in msg, msg
    assert msg.startswith("s.toml"), msg
    return msg


# ------------------------------------------------------------------- valid
def test_parse_quickstart() -> None:
    spec = load_study_file(QUICKSTART)
    assert isinstance(spec, StudySpec)
    assert spec.study.name == "quickstart"
    assert spec.study.seed == 1
    assert spec.study.description.startswith("Pareto front")
    assert spec.model.name == "toy_point"
    assert spec.model.params == {"dim": 2}
    assert [o.name for o in spec.objectives] == ["toy_distance"] * 3
    assert [o.params["anchor"] for o in spec.objectives] == [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    assert spec.scalarization.name == "chebyshev" and spec.scalarization.params == {}
    assert spec.solver.name == "toy_analytic"
    assert (spec.search.name, spec.search.params) == ("lattice", {"divisions": 6})
    assert (spec.executor.kind, spec.executor.workers, spec.executor.address) == ("process", 2, None)
    assert spec.reference is not None  # the twin experiment (data/references/toy_twin.csv)
    assert spec.reference.path == "{data}/references/toy_twin.csv"
    assert [(m.name, m.label, m.params) for m in spec.reference.metrics] == [
        ("rms_sd", "dev_curve", {"quantities": ["toy_x0", "toy_x1"]})
    ]
    assert spec.resolve(spec.reference.path).is_file()
    assert spec.normalization.kind == "anchors"
    assert spec.storage.path is None and spec.storage.trajectories is True
    assert spec.source_text == QUICKSTART.read_text(encoding="utf-8")
    assert Path(spec.base_dir) == QUICKSTART.resolve().parent


def test_defaults_of_a_minimal_file() -> None:
    spec = parse_study(MINIMAL)
    assert spec.study.name == "study" and spec.study.seed == 0
    assert spec.scalarization.name == "chebyshev"
    assert spec.executor.kind == "process" and spec.executor.workers is None
    assert spec.normalization.kind == "anchors"
    assert spec.reference is None
    assert spec.base_dir == "."
    assert spec.source_text == MINIMAL


def test_plugin_settings_are_kept_for_the_plugin() -> None:
    spec = parse_study(MINIMAL + '\n[scalarization]\nname = "augmented_chebyshev"\nrho = 0.01\n')
    assert spec.scalarization.params == {"rho": 0.01}
    assert "name" not in spec.search.params


def test_reference_section_and_metric_labels() -> None:
    spec = parse_study(MINIMAL + """
[reference]
path = "ref.csv"
penalty = 50.0
[[reference.metrics]]
name = "rms_sd"
quantities = ["toy_x0"]
[[reference.metrics]]
name = "rms_sd"
label = "rms_x1"
quantities = ["toy_x1"]
""")
    ref = spec.reference
    assert ref is not None
    assert ref.path == "ref.csv" and ref.penalty == 50.0
    assert [m.label for m in ref.metrics] == ["", "rms_x1"]
    assert ref.metrics[1].params == {"quantities": ["toy_x1"]}


def test_fixed_normalization_and_dask_are_accepted_when_complete() -> None:
    spec = parse_study(MINIMAL + """
[normalization]
kind = "fixed"
utopia = [0.0, 0.0]
nadir = [1.0, 2.0]
[executor]
kind = "dask"
address = "tcp://127.0.0.1:8786"
""")
    assert spec.normalization.nadir == [1.0, 2.0]
    assert spec.executor.address == "tcp://127.0.0.1:8786"


def test_spec_is_frozen() -> None:
    spec = parse_study(MINIMAL)
    with pytest.raises(ValidationError, match="frozen"):
        spec.study.seed = 3  # type: ignore[misc]


def test_resolve_is_relative_to_the_study_folder(tmp_path: Path) -> None:
    p = tmp_path / "sub" / "s.toml"
    p.parent.mkdir()
    p.write_text(MINIMAL, encoding="utf-8")
    spec = load_study_file(p)
    assert spec.resolve("ref.csv") == p.resolve().parent / "ref.csv"
    assert spec.resolve("/abs/ref.csv") == Path("/abs/ref.csv")


# ------------------------------------------------------------ error paths
@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        ('[executor]\nkind = "mpi"\n',
         "executor.kind: Input should be 'process', 'thread', 'serial' or 'dask'; got 'mpi'"),
        ('[normalization]\nkind = "minmax"\n',
         "normalization.kind: Input should be 'anchors', 'none' or 'fixed'; got 'minmax'"),
    ],
)
def test_literal_field_lists_allowed_values(extra: str, expected: str) -> None:
    assert config_error(MINIMAL + extra) == f"s.toml: {expected}"


@pytest.mark.parametrize(
    ("extra", "path", "hint", "allowed"),
    [
        ('[executor]\nkindd = "serial"\n', "executor.kindd", " (did you mean 'kind'?)",
         "kind, workers, address, connect_timeout"),
        ('[study]\nnmae = "x"\n', "study.nmae", " (did you mean 'name'?)",
         "name, description, seed, warm_start, warm_start_from"),
        ('[storage]\ntrajectory = true\n', "storage.trajectory", " (did you mean 'trajectories'?)",
         "path, trajectories"),
        ('[normalization]\nutopian = [0.0]\n', "normalization.utopian", " (did you mean 'utopia'?)",
         "kind, utopia, nadir, anchors_from, cache"),
        ('[reference]\npath = "r.csv"\nfoo = 1\n', "reference.foo", "", "path, metrics, penalty"),
        ("[foo]\nx = 1\n", "foo", "",
         ("study, model, objectives, scalarization, solver, search, reference, normalization, "
          "executor, storage")),
    ],
)
def test_unknown_key_names_path_and_allowed_keys(extra: str, path: str, hint: str,
                                                 allowed: str) -> None:
    msg = config_error(MINIMAL + extra)
    assert msg == f"s.toml: {path}: unknown key{hint}; allowed keys: {allowed}"


@pytest.mark.parametrize("key", ["base_dir", "source_text"])
def test_internal_fields_are_not_study_keys(key: str) -> None:
    msg = config_error(f'{key} = "x"\n' + MINIMAL)
    assert msg == f"s.toml: {key}: unknown key"
    # and they are not offered as allowed keys
    msg = config_error(MINIMAL + "[foo]\nx = 1\n")
    assert key not in msg


def test_objective_error_names_the_list_index() -> None:
    text = MINIMAL.replace('name = "toy_distance"\nanchor = [1.0, 0.0]', 'name = 3\nanchor = [1.0, 0.0]')
    assert config_error(text) == "s.toml: objectives[1].name: Input should be a valid string; got 3"
    text = MINIMAL.replace('name = "toy_distance"\nanchor = [1.0, 0.0]', "anchor = [1.0, 0.0]")
    assert config_error(text) == "s.toml: objectives[1].name: required key is missing"


def without_section(text: str, header: str) -> str:
    """``text`` without the block that starts at the line ``header`` (up to a blank line)."""
    out, skipping = [], False
    for line in text.splitlines():
        if line == header:
            skipping = True
        elif skipping and not line.strip():
            skipping = False
        if not skipping:
            out.append(line)
    return "\n".join(out) + "\n"


@pytest.mark.parametrize("section", ["model", "solver", "search"])
def test_missing_required_section(section: str) -> None:
    text = without_section(MINIMAL, f"[{section}]")
    assert f"[{section}]" not in text and "[[objectives]]" in text
    assert config_error(text) == f"s.toml: {section}: required key is missing"


def test_missing_objectives_and_empty_objectives() -> None:
    no_obj = without_section(without_section(MINIMAL, "[[objectives]]"), "[[objectives]]")
    assert "objectives" not in no_obj and "[solver]" in no_obj
    assert config_error(no_obj) == "s.toml: objectives: required key is missing"
    msg = config_error("objectives = []\n" + no_obj)
    assert msg.startswith("s.toml: objectives: ")
    assert "at least 1" in msg


def test_plugin_section_that_is_not_a_table() -> None:
    text = MINIMAL.replace('[model]\nname = "toy_point"\n', 'model = "toy_point"\n')
    msg = config_error(text)
    assert msg.startswith("s.toml: model: ")
    assert "dictionary" in msg


def test_plugin_section_without_name() -> None:
    assert config_error(MINIMAL + "[scalarization]\nrho = 0.1\n") == (
        "s.toml: scalarization.name: required key is missing"
    )


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("-1", "study.seed: must be >= 0; got -1"),
        ('"1"', "study.seed: Input should be a valid integer; got '1'"),
        ("1.0", "study.seed: Input should be a valid integer; got 1.0"),
        ("true", "study.seed: Input should be a valid integer; got True"),
    ],
)
def test_bad_seed(value: str, fragment: str) -> None:
    assert config_error(MINIMAL + f"[study]\nseed = {value}\n") == f"s.toml: {fragment}"


def test_fixed_normalization_without_nadir() -> None:
    msg = config_error(MINIMAL + '[normalization]\nkind = "fixed"\nutopia = [0.0, 0.0]\n')
    assert msg.startswith("s.toml: normalization: ")
    assert "kind = 'fixed' needs both 'utopia' and 'nadir'" in msg


def test_utopia_without_fixed_normalization() -> None:
    msg = config_error(MINIMAL + "[normalization]\nnadir = [1.0, 1.0]\n")
    assert msg.startswith("s.toml: normalization: ")
    assert "only allowed with kind = 'fixed'" in msg


def test_dask_without_address() -> None:
    msg = config_error(MINIMAL + '[executor]\nkind = "dask"\n')
    assert msg.startswith("s.toml: executor: ")
    assert "needs 'address'" in msg


def test_workers_must_be_positive() -> None:
    assert config_error(MINIMAL + "[executor]\nworkers = 0\n") == (
        "s.toml: executor.workers: must be >= 1; got 0"
    )


def test_reference_errors() -> None:
    assert config_error(MINIMAL + "[reference]\npenalty = 1.0\n") == (
        "s.toml: reference.path: required key is missing"
    )
    assert config_error(MINIMAL + '[reference]\npath = "r.csv"\npenalty = -1.0\n') == (
        "s.toml: reference.penalty: must be > 0; got -1.0"
    )
    msg = config_error(MINIMAL + '[reference]\npath = "r.csv"\n'
                       '[[reference.metrics]]\nname = "rms_sd"\n'
                       '[[reference.metrics]]\nname = "rms_sd"\n')
    assert msg.startswith("s.toml: reference: ")
    assert "metric labels must be unique" in msg and "rms_sd" in msg
    msg = config_error(MINIMAL + '[reference]\npath = "r.csv"\n[[reference.metrics]]\nlabel = "a"\n')
    assert msg == "s.toml: reference.metrics[0].name: required key is missing"


def test_storage_wrong_type() -> None:
    assert config_error(MINIMAL + '[storage]\ntrajectories = "yes"\n') == (
        "s.toml: storage.trajectories: Input should be a valid boolean; got 'yes'"
    )


def test_several_errors_are_counted() -> None:
    msg = config_error(MINIMAL + '[study]\nseed = -1\nnmae = "x"\n')
    assert msg.endswith("(and 1 more error(s))")


def test_multiline_value_keeps_the_message_single_line() -> None:
    msg = config_error(MINIMAL + '[study]\nseed = """a\nb"""\n')
    assert msg.startswith("s.toml: study.seed: ")


@pytest.mark.parametrize("text", ["this is = = not toml", "[model\nname = 'x'", "a = 1\na = 2\n"])
def test_not_toml(text: str) -> None:
    msg = config_error(text)
    assert msg.startswith("s.toml is not valid TOML: ")


def test_load_missing_file(tmp_path: Path) -> None:
    p = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match="study file not found") as info:
        load_study_file(p)
    assert str(p) in str(info.value)
    with pytest.raises(ConfigError, match="study file not found"):
        load_study_file(tmp_path)  # a folder is not a study file


def test_load_not_toml_file(tmp_path: Path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text("[model\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_study_file(p)
    assert str(info.value).startswith(f"{p} is not valid TOML: ")
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ConfigError, match="is not valid TOML: it is not UTF-8 text"):
        load_study_file(p)


def test_load_error_names_the_file(tmp_path: Path) -> None:
    p = tmp_path / "s.toml"
    p.write_text(MINIMAL + '[executor]\nkind = "mpi"\n', encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_study_file(p)
    assert str(info.value).startswith(f"{p}: executor.kind: ")


# ------------------------------------------------------- sections directly
def test_sections_validate_on_their_own() -> None:
    assert ExecutorSection(kind="serial").workers is None
    with pytest.raises(ValueError):
        ExecutorSection(kind="dask")
    with pytest.raises(ValueError):
        NormalizationSection(kind="fixed", nadir=[1.0])


# -------------------------------------------------------------- expand_path
def test_expand_shared_data(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("PARETOGAIT_SHARED_DATA", str(tmp_path / "shared"))
    monkeypatch.setenv("PARETOGAIT_DATA", str(tmp_path / "data"))
    base = tmp_path / "studies"
    assert expand_path("{shared_data}/falisse2019/x.csv", base) == tmp_path / "shared/falisse2019/x.csv"
    assert expand_path("{data}/models/m.xml", base) == tmp_path / "data/models/m.xml"
    assert expand_path("ref.csv", base) == base / "ref.csv"
    assert expand_path("/abs/ref.csv", base) == Path("/abs/ref.csv")
    home = Path("~").expanduser()
    assert expand_path("~/ref.csv", base) == home / "ref.csv"


def test_expand_shared_data_default(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PARETOGAIT_SHARED_DATA", raising=False)
    got = expand_path("{shared_data}/x.csv", Path("/elsewhere"))
    assert got == paths.project_root().parent / "shared" / "data" / "x.csv"
    assert got.is_absolute()
