"""The training CLI (``paretogait reflex train``, also ``python -m paretogait_plugins.solvers.reflex.train``): bad input is one line, exit 2."""

from __future__ import annotations

from paretogait_plugins.solvers.reflex import train

from paretogait import paths

ROOT = paths.project_root()


def test_train_track_weight_needs_a_reference(tmp_path, capsys):
    rc = train.main([str(ROOT / "studies" / "walking_reflex.toml"), "--out", str(tmp_path / "o.json"),
                     "--track-weight", "5", "--generations", "0"])
    assert rc == 2 and "needs --reference" in capsys.readouterr().err


def test_train_cli_missing_study_is_a_one_line_error(tmp_path, capsys):
    assert train.main([str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "missing.toml" in err and err.count("\n") == 1


def test_train_cli_foreign_checkpoint_is_a_one_line_error(tmp_path, capsys):
    ck = tmp_path / "ck.pkl"
    ck.write_bytes(b"not a pickle")
    rc = train.main([str(ROOT / "studies" / "walking_reflex.toml"), "--out", str(tmp_path / "o.json"),
                     "--checkpoint", str(ck), "--generations", "1"])
    assert rc == 2 and "cannot be read" in capsys.readouterr().err
    assert not (tmp_path / "o.json").exists() and ck.read_bytes() == b"not a pickle"  # nothing overwritten


def test_reflex_tools_are_paretogait_subcommands(tmp_path):
    from typer.testing import CliRunner

    from paretogait.cli.app import app

    runner = CliRunner()
    for cmd in (["reflex", "--help"], ["reflex", "train", "--help"], ["reflex", "reference", "--help"]):
        res = runner.invoke(app, cmd)
        assert res.exit_code == 0, res.output
    assert "--track-weight" in runner.invoke(app, ["reflex", "train", "--help"]).output
    assert "--utopia" in runner.invoke(app, ["reflex", "reference", "--help"]).output
    res = runner.invoke(app, ["reflex", "train", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o.json")])
    assert res.exit_code == 2 and "missing.toml" in res.output
    res = runner.invoke(app, ["reflex", "reference", str(ROOT / "studies" / "running_collocation.toml"),
                              "--out", str(tmp_path / "r.json"), "--utopia", "0,x", "--nadir", "1,1"])
    assert res.exit_code == 2 and "comma-separated numbers" in res.output
    assert not (tmp_path / "o.json").exists() and not (tmp_path / "r.json").exists()
