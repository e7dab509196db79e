"""Benchmark: the README quick start end to end, and the report of a 500-evaluation study.

Not a test (pytest does not collect ``bench_*.py``).  Run from the repository root:

    python tests/benchmarks/bench_quickstart.py            # both parts
    python tests/benchmarks/bench_quickstart.py --report   # only the 500-evaluation report

Part 1 clones the repository's committed HEAD into a temporary folder with no
``../shared`` beside it, and runs the README quick start's first command
there exactly as written (``python3 -m venv .venv && .venv/bin/pip install
-e . && ... study run ... && ... study report ...``), timing each piece.
pip installs from whatever index the machine is configured with (a warm
local cache makes set-up faster than on a first install).

Part 2 runs a toy study of 528 search evaluations (simplex lattice, 31
divisions, 3 objectives; plus 3 anchors) and times ``build_report`` on it.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _quick_start_command() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.*?)```", section, flags=re.DOTALL)[0].strip()


def bench_quick_start() -> None:
    cmd = _quick_start_command()
    parts = [p.strip() for p in cmd.split("&&")]
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "paretogait"
        subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
        assert not (clone.parent / "shared").exists()
        env = {k: v for k, v in os.environ.items()
               if k not in ("PARETOGAIT_SHARED_DATA", "PARETOGAIT_DATA", "VIRTUAL_ENV")}
        total = 0.0
        for part in parts:
            t0 = time.perf_counter()
            subprocess.run(shlex.split(part), cwd=clone, env=env, check=True,
                           stdout=subprocess.DEVNULL)
            dt = time.perf_counter() - t0
            total += dt
            print(f"{dt:8.1f} s  {part}")
        print(f"{total:8.1f} s  quick start end to end (target < 300 s)")
        report = clone / "out" / "quickstart_gait_report"
        print("report files:", ", ".join(sorted(p.name for p in report.iterdir())))


def bench_report_500() -> None:
    from paretogait.report import build_report
    from paretogait.runner import Study

    text = (ROOT / "studies" / "quickstart.toml").read_text(encoding="utf-8")
    text = text.replace("divisions = 6", "divisions = 31")
    text = text.replace('"{data}/references/toy_twin.csv"',
                        repr(str(ROOT / "data" / "references" / "toy_twin.csv")).replace("'", '"'))
    with tempfile.TemporaryDirectory() as tmp:
        study_file = Path(tmp) / "toy500.toml"
        study_file.write_text(text, encoding="utf-8")
        t0 = time.perf_counter()
        summary = Study.from_file(study_file, out=Path(tmp) / "toy500.h5").run(progress=False)
        print(f"{time.perf_counter() - t0:8.1f} s  toy study: {summary.n_evaluations} search "
              f"evaluations + {summary.n_anchors} anchors")
        t0 = time.perf_counter()
        res = build_report(Path(tmp) / "toy500.h5", Path(tmp) / "report", progress=True)
        print(f"{time.perf_counter() - t0:8.1f} s  report of {summary.n_evaluations} evaluations "
              f"(target < 60 s): {', '.join(sorted(res.files))}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--report", action="store_true", help="only the 500-evaluation report")
    args = ap.parse_args()
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.2f}")
    if not args.report:
        bench_quick_start()
    bench_report_500()


if __name__ == "__main__":
    main()
