"""The training CLI (``python -m paretogait_plugins.solvers.reflex.train``): bad input is one line, exit 2."""

from __future__ import annotations

from paretogait import paths
from paretogait_plugins.solvers.reflex import train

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
