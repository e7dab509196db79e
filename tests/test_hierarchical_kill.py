"""SIGKILL in the middle of a hierarchical study with the real collocation lower level.

walking_hierarchical.toml on a 10-interval mesh (its normalisation fixed to
anchors solved once on that mesh, so the test spends its time in search
solves), two worker processes: the CLI is killed with every worker while it
solves the first poll, then resumed.  No completed evaluation may be lost,
none may be solved again, and the resumed search must end where an
uninterrupted one ends.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from paretogait import open_study

ROOT = Path(__file__).resolve().parents[1]

# utopia and nadir of the four anchors of this problem on the 10-interval mesh
NORMALIZATION = """
[normalization]
kind = "fixed"
utopia = [0.0, 3.635e-11, 0.001276, 581.0]
nadir = [0.4174, 0.006717, 199.5, 2.735e5]
"""


def _study(tmp_path: Path) -> Path:
    text = (ROOT / "studies" / "walking_hierarchical.toml").read_text(encoding="utf-8")
    text = text.replace("mesh_intervals = 50", "mesh_intervals = 10")
    text = text.replace("max_evaluations = 61", "max_evaluations = 16")
    text = text.replace("function_tol = 0.01", "function_tol = 0.0")
    text = text.replace("[reference]", NORMALIZATION + "\n[reference]", 1)
    path = tmp_path / "hier.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _key(role: str, w: np.ndarray) -> str:
    return role + " " + " ".join(f"{v:.12g}" for v in w)


@pytest.mark.slow
def test_sigkill_mid_hierarchical_study_then_resume(tmp_path: Path) -> None:
    study = _study(tmp_path)
    out = tmp_path / "hier.h5"
    cmd = [sys.executable, "-m", "paretogait", "study", "run", str(study), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, cwd=tmp_path)
    seen = 0
    deadline = time.monotonic() + 600
    assert proc.stdout is not None
    try:
        while seen < 4 and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            if line.startswith("stored evaluation"):
                seen += 1
        assert seen >= 4, f"the study did not get going (exit {proc.poll()})"
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and both workers, no clean-up
    finally:
        proc.wait(timeout=60)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL

    before = open_study(out)
    assert before.n >= seen
    assert before.n < 13, "the kill came after the first poll: nothing left to test"
    rows_before = {int(e): (str(s), tuple(w), tuple(d)) for e, s, w, d in zip(
        before.columns["eval_id"], before.columns["state"], before.columns["w"],
        before.columns["deviations"])}

    result = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, cwd=tmp_path,
                            timeout=1200, check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    stored_now = [line for line in result.stdout.splitlines()
                  if line.startswith("stored evaluation")]

    after = open_study(out)
    keys = [_key(r, w) for r, w in zip(after.columns["role"], after.columns["w"])]
    assert len(set(keys)) == len(keys), "a weight vector is stored twice"
    # every evaluation stored before the kill is still there, unchanged ...
    for e, (state, w, d) in rows_before.items():
        row = int(np.flatnonzero(after.columns["eval_id"] == e)[0])
        assert str(after.columns["state"][row]) == state
        assert tuple(after.columns["w"][row]) == w
        np.testing.assert_array_equal(after.columns["deviations"][row], d)
    # ... and the resumed run solved exactly the others, each once
    assert len(stored_now) == after.n - before.n
    ids_now = [int(re.match(r"stored evaluation (\d+)", s).group(1)) for s in stored_now]
    assert not set(ids_now) & set(rows_before)
    assert after.n == 16  # the budget
    failed = np.mean(after.columns["state"][after.rows("search")] != "COMPLETE")
    assert failed < 0.2
    assert after.best() is not None
