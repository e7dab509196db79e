"""A study killed with SIGKILL mid-run and resumed keeps everything it stored.

A real subprocess (the CLI, with a real process pool) is killed while it is
solving: the runner alone (``solving``; its workers and the multiprocessing
resource tracker must end by themselves within 5 s and release its output),
or the whole process group (``writing``).  The file must open, hold every
evaluation stored before the kill, and the resumed run must solve none of
them again.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from paretogait import open_study
from paretogait.testing.toy import TOY_PROBLEM_THREE

STUDY = """
[study]
name = "killme"
seed = 7

""" + TOY_PROBLEM_THREE + """
[solver]
name = "toy_analytic"
delay = 0.05
log_path = "{log}"

[search]
name = "lattice"
divisions = 8
batch_size = 6

[executor]
kind = "process"
workers = 2
"""


def _session_processes(sid: int) -> dict[int, str]:
    """Live (not zombie) processes of session ``sid``: pid -> command line."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
            cmdline = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ")
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        state, session = fields[0], int(fields[3])
        if session == sid and state not in ("Z", "X"):
            out[int(entry)] = cmdline.decode(errors="replace")[:120]
    return out


def _solved(log: Path) -> list[str]:
    return log.read_text().splitlines() if log.exists() else []


def _key(w: np.ndarray) -> str:
    return " ".join(f"{v:.12g}" for v in w)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["solving", "writing"])
def test_sigkill_then_resume(tmp_path: Path, case: str) -> None:
    """``solving``: 2 worker processes, 50 ms per solve, killed while solving.
    ``writing``: instant solves in the runner's process, so that the kill is
    likely to land inside an HDF5 append."""
    log = tmp_path / "solves.log"
    study = tmp_path / "killme.toml"
    text = STUDY.format(log=log)
    kill_after, divisions = 12, 8
    if case == "writing":
        kill_after, divisions = 150, 24
        text = text.replace("delay = 0.05", "delay = 0.0").replace('"process"', '"serial"')
        text = text.replace("divisions = 8", f"divisions = {divisions}")
    study.write_text(text)
    out = tmp_path / "killme.h5"
    cmd = [sys.executable, "-m", "paretogait", "study", "run", str(study), "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, cwd=tmp_path)
    seen = 0
    deadline = time.monotonic() + 120
    assert proc.stdout is not None
    try:
        while seen < kill_after and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if not line:
                break
            if line.startswith("stored evaluation"):
                seen += 1
        assert seen >= kill_after, f"the study did not get going (exit {proc.poll()})"
        if case == "solving":
            helpers = set(_session_processes(proc.pid)) - {proc.pid}
            assert len(helpers) >= 3, helpers  # 2 workers and the resource tracker
            os.kill(proc.pid, signal.SIGKILL)  # the runner only, no clean-up
            proc.wait(timeout=30)
            deadline = time.monotonic() + 5.0
            while _session_processes(proc.pid) and time.monotonic() < deadline:
                time.sleep(0.1)
            survivors = _session_processes(proc.pid)
            assert not survivors, f"outlived the runner by 5 s: {survivors}"
            proc.stdout.read()  # end of file: nothing holds the runner's output open
        else:
            os.killpg(proc.pid, signal.SIGKILL)  # the runner and every worker, no clean-up
    finally:
        if _session_processes(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL

    with h5py.File(out, "r") as f:  # opens without error
        assert f.attrs["format"] == "paretogait-study"
    before = open_study(out)
    assert before.n >= seen  # every evaluation reported as stored is in the file
    n_total = 3 + (divisions + 1) * (divisions + 2) // 2  # anchors + lattice points
    assert before.n < n_total, "the kill came too late to test anything"
    stored_before = {(r, _key(w)) for r, w in zip(before.columns["role"], before.columns["w"])}
    solves_before = len(_solved(log))

    result = subprocess.run(cmd + ["--resume", "--quiet"], capture_output=True, text=True,
                            cwd=tmp_path, timeout=300, check=False)
    assert result.returncode == 0, result.stdout + result.stderr

    after = open_study(out)
    assert after.n == n_total
    keys_after = [(r, _key(w)) for r, w in zip(after.columns["role"], after.columns["w"])]
    assert len(set(keys_after)) == n_total, "an evaluation is stored twice"
    assert stored_before <= set(keys_after)
    assert len(set(after.columns["eval_id"])) == n_total
    # nothing stored before the kill was solved again after it
    resolved = set(_solved(log)[solves_before:])
    assert resolved, "the resumed run solved nothing"
    assert not resolved & {f"{r} {k}" for r, k in stored_before}
    assert set(after.columns["state"]) == {"COMPLETE"}
