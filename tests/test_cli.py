"""The command line, through Typer's CliRunner: output, exit codes, one-line errors."""

from __future__ import annotations

import csv
from pathlib import Path

import h5py
import pytest

from paretogait.testing.cli import assert_user_error, invoke


@pytest.mark.parametrize("cmd", [[], ["plugins"], ["study"], ["plugins", "list"],
                                 ["study", "run"], ["study", "show"], ["study", "export"],
                                 ["study", "check"]])
def test_help_on_every_command(cmd: list[str]) -> None:
    result = invoke(*cmd, "--help")
    assert result.exit_code == 0
    assert "Usage" in result.output


def test_plugins_list_shows_every_family_with_builtins() -> None:
    result = invoke("plugins", "list")
    assert result.exit_code == 0
    out = result.output
    for family, name in [("models", "toy_point"), ("objectives", "soft_max_activation"),
                         ("scalarizations", "chebyshev"), ("solvers", "toy_analytic"),
                         ("searches", "lattice"), ("searches", "fixed"), ("metrics", "rms_sd")]:
        assert family in out and name in out


def test_plugins_list_unknown_family() -> None:
    assert_user_error(invoke("plugins", "list", "--family", "nope"), "unknown plugin family")


def test_run_show_export(toy_two, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    result = invoke("study", "run", toy_two(), "--out", out, "--quiet")
    assert result.exit_code == 0, result.output
    assert "5 search evaluations (5 new, 0 failed) + 2 anchors (2 new)," in result.output
    result = invoke("study", "show", out)
    assert result.exit_code == 0
    assert "toy2" in result.output and "Pareto front (objectives): 5" in result.output
    result = invoke("study", "export", out, "--csv", tmp_path / "csv", "--toml", tmp_path / "x.toml")
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader((tmp_path / "csv" / "evaluations.csv").open()))
    assert len(rows) == 7 and {r["role"] for r in rows} == {"anchor", "search"}
    assert float(rows[0]["w_toy_distance"]) + float(rows[0]["w_toy_distance#2"]) == 1.0
    pareto = list(csv.DictReader((tmp_path / "csv" / "pareto.csv").open()))
    assert len(pareto) == 5
    assert (tmp_path / "x.toml").read_text() == toy_two().read_text()


def test_run_twice_without_resume_refuses(toy_two, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    assert invoke("study", "run", toy_two(), "--out", out, "-q").exit_code == 0
    assert_user_error(invoke("study", "run", toy_two(), "--out", out), "already exists", "--resume")
    result = invoke("study", "run", toy_two(), "--out", out, "--resume", "-q")
    assert result.exit_code == 0 and "(0 new" in result.output


# ------------------------------------------------------------------ bad input
def test_unknown_plugin_name(toy_two, tmp_path: Path) -> None:
    path = toy_two(search='name = "latice"')
    assert_user_error(invoke("study", "run", path, "--out", tmp_path / "s.h5"),
                      "unknown search plugin 'latice'", "did you mean 'lattice'", "fixed")


def test_unknown_key(write_study, toy_two, tmp_path: Path) -> None:
    text = toy_two().read_text().replace('[executor]\n', '[executor]\nworkerz = 2\n')
    assert_user_error(invoke("study", "run", write_study(text), "--out", tmp_path / "s.h5"),
                      "executor.workerz", "unknown key", "workers")


def test_unknown_plugin_setting(toy_two, tmp_path: Path) -> None:
    path = toy_two(search='name = "lattice"\ndivisons = 3')
    assert_user_error(invoke("study", "run", path, "--out", tmp_path / "s.h5"),
                      "search.divisons", "allowed: divisions, batch_size")


def test_wrong_type(toy_two, tmp_path: Path) -> None:
    path = toy_two(search='name = "lattice"\ndivisions = "four"')
    assert_user_error(invoke("study", "run", path, "--out", tmp_path / "s.h5"),
                      "search.divisions", "integer", "'four'")


def test_wrong_type_in_section(write_study, toy_two, tmp_path: Path) -> None:
    text = toy_two().read_text().replace('seed = 3', 'seed = "three"')
    assert_user_error(invoke("study", "run", write_study(text), "--out", tmp_path / "s.h5"),
                      "study.seed")


def test_wrong_literal_lists_allowed_values(toy_two, tmp_path: Path) -> None:
    path = toy_two(executor="cluster")
    assert_user_error(invoke("study", "run", path, "--out", tmp_path / "s.h5"),
                      "executor.kind", "'process'", "'dask'")


@pytest.mark.parametrize("weights,msg", [
    ("[[0.5, 0.6]]", "must sum to 1"),
    ("[[1.2, -0.2]]", "must be >= 0"),
    ("[[1.0]]", "must have 2 entries"),
])
def test_bad_weights(toy_two, tmp_path: Path, weights: str, msg: str) -> None:
    path = toy_two(search=f'name = "fixed"\nweights = {weights}')
    assert_user_error(invoke("study", "run", path, "--out", tmp_path / "s.h5"),
                      "search.weights[0]", msg)
    assert not (tmp_path / "s.h5").exists()


def test_missing_reference_file(toy_two, tmp_path: Path) -> None:
    path = toy_two(extra='[reference]\npath = "missing.csv"\n[[reference.metrics]]\n'
                   'name = "rms_sd"\nquantities = ["toy_x0"]\n')
    assert_user_error(invoke("study", "run", path, "--out", tmp_path / "s.h5"),
                      "reference file not found", "missing.csv")


def test_study_file_not_toml(write_study, tmp_path: Path) -> None:
    path = write_study("[model\nname = 'x'")
    assert_user_error(invoke("study", "run", path, "--out", tmp_path / "s.h5"), "is not valid TOML")


def test_study_file_missing(tmp_path: Path) -> None:
    assert_user_error(invoke("study", "run", tmp_path / "nope.toml"), "study file not found")


def test_hdf5_file_that_is_not_a_study(tmp_path: Path) -> None:
    p = tmp_path / "other.h5"
    with h5py.File(p, "w") as f:
        f["x"] = [1, 2, 3]
    before = p.read_bytes()
    for cmd in (["study", "show", p], ["study", "export", p, "--csv", tmp_path / "o"]):
        assert_user_error(invoke(*cmd), "not a paretogait study")
    assert p.read_bytes() == before


def test_file_that_is_not_hdf5(tmp_path: Path) -> None:
    p = tmp_path / "text.h5"
    p.write_text("hello")
    assert_user_error(invoke("study", "show", p), "not a paretogait study", "not a readable HDF5")


def test_resume_onto_a_non_study_file_keeps_it(toy_two, tmp_path: Path) -> None:
    p = tmp_path / "other.h5"
    with h5py.File(p, "w") as f:
        f["x"] = [1, 2, 3]
    before = p.read_bytes()
    assert_user_error(invoke("study", "run", toy_two(), "--out", p, "--resume"),
                      "not a paretogait study")
    assert p.read_bytes() == before


def test_export_needs_a_target(toy_two, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    invoke("study", "run", toy_two(), "--out", out, "-q")
    assert_user_error(invoke("study", "export", out), "nothing to export")


# ------------------------------------------------------------ study show/export
def test_show_escapes_markup_so_nan_of_failed_rows_shows(toy_two, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    path = toy_two(search='name = "lattice"\ndivisions = 2', solver_extra="max_iter = 0",
                   extra='[normalization]\nkind = "none"\n')
    assert invoke("study", "run", path, "--out", out, "-q").exit_code == 0
    result = invoke("study", "show", out)
    assert result.exit_code == 0, result.output
    assert "FAIL" in result.output
    assert "[nan, nan]" in result.output  # the F of a failed row (not eaten as a rich tag)


def test_show_and_export_a_study_another_process_writes(toy_two, tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    import subprocess
    import sys

    out = tmp_path / "s.h5"
    assert invoke("study", "run", toy_two(), "--out", out, "-q").exit_code == 0
    monkeypatch.delenv("HDF5_USE_FILE_LOCKING", raising=False)
    hold = ("import sys, time, h5py\nf = h5py.File(sys.argv[1], 'a')\nprint('open', flush=True)\n"
            "time.sleep(120)\n")
    proc = subprocess.Popen([sys.executable, "-c", hold, str(out)], stdout=subprocess.PIPE,
                            text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "open"
        result = invoke("study", "show", out)
        assert result.exit_code == 0, result.output
        assert "is being written by another process" in result.stderr
        assert "not a readable HDF5 file" not in result.output
        assert "Pareto front (objectives): 5" in result.stdout
        result = invoke("study", "export", out, "--csv", tmp_path / "csv")
        assert result.exit_code == 0, result.output
        assert len(list(csv.DictReader((tmp_path / "csv" / "evaluations.csv").open()))) == 7
        assert_user_error(invoke("study", "run", toy_two(), "--out", out, "--resume"),
                          "is being written by another process")
    finally:
        proc.kill()
        proc.wait()


def test_export_csv_has_info_columns(tmp_path: Path) -> None:
    import numpy as np

    from paretogait.records import Evaluation, SolveResult
    from paretogait.storage import StudyStore

    out = tmp_path / "s.h5"
    infos = [{"stance_fraction": 0.6, "max_penetration": 1e-4}, {},
             {"peak_vertical_grf_bw": 1.25, "stance_fraction": 0.58}]
    with StudyStore.create(out, study_text="", study_name="x", objective_names=["a", "b"],
                           metric_labels=[], plugins=[], problem_token="t") as store:
        for k, info in enumerate(infos):
            store.append(Evaluation(k, np.array([0.5, 0.5]), deviations=np.array([]),
                                    result=SolveResult("COMPLETE", np.array([1.0, k]), info=info)))
    result = invoke("study", "export", out, "--csv", tmp_path / "csv")
    assert result.exit_code == 0, result.output
    with (tmp_path / "csv" / "evaluations.csv").open() as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        header = reader.fieldnames
    assert header[-3:] == ["info_max_penetration", "info_peak_vertical_grf_bw",
                           "info_stance_fraction"]
    assert [r["info_stance_fraction"] for r in rows] == ["0.6", "", "0.58"]
    assert [r["info_max_penetration"] for r in rows] == ["0.0001", "", ""]
    assert [r["info_peak_vertical_grf_bw"] for r in rows] == ["", "", "1.25"]


# --------------------------------------------------- errors name the study file
@pytest.mark.parametrize("search,fragment", [
    ('name = "lattice"\ndivisons = 3', "search.divisons: unknown setting of plugin 'lattice'"),
    ('name = "lattice"\ndivisions = "four"', "search.divisions: Input should be a valid integer"),
    ('name = "latice"', "search.name: unknown search plugin 'latice'"),
    ('name = "lattice"\ndivisions = 0', "search.divisions: must be >= 1; got 0"),
    ('name = "fixed"\nweights = [[0.5, 0.6]]', "search.weights[0]"),
])
def test_plugin_errors_start_with_the_study_file(toy_two, tmp_path: Path, search: str,
                                                 fragment: str) -> None:
    path = toy_two(search=search)
    result = invoke("study", "run", path, "--out", tmp_path / "s.h5")
    assert_user_error(result, fragment)
    assert result.stderr.startswith(f"error: {path}: {fragment}"), result.stderr
