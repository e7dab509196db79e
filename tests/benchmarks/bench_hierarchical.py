"""The hierarchical study end to end, and storage at study scale (run on demand).

    python tests/benchmarks/bench_hierarchical.py study [STUDY.toml] [--out S.h5] [--resume]
    python tests/benchmarks/bench_hierarchical.py storage [--n 2000] [--solution-size 6000]

``study`` runs a study file (default ``studies/walking_hierarchical.toml``)
through the CLI's code path (``Study.run``) and prints: wall time (anchors
included on a first run), number of lower-level solves (anchor and search,
new in this run), the share of failed solves, solves per minute, and the
best evaluation (``StoredStudy.best()``) against the equal-weights
evaluation when the study has one.  Targets printed beside the figures:
whole study < 20 min on 2 cores, < 5 % failed solves.

``storage`` builds a study file of ``--n`` evaluations on the toy problem,
each with a warm-start solution of ``--solution-size`` floats (a 50-interval
collocation solution is about that size), a trajectory and 40 ``info``
figures (the per-quantity deviation report of three metrics), and prints:

1. the time to append the last 200 evaluations (the Pareto fronts kept on
   append: an append does not grow with the study);
2. the time to resume the finished study (``Study.run`` with ``--resume``:
   open, truncate-check, read every column, answer every weight vector from
   the file, warm-start lookup) and to read it (``open_study``) and show it
   (``paretogait study show``).

It uses only the storage API that existed before this change
(``StudyStore.create``/``append``, ``Study.run``), so the same script runs
on an older checkout for comparison (``PYTHONPATH=/that/checkout``).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from machine import cpu_model  # tests/benchmarks/machine.py, beside this script

from paretogait.testing.toy import TOY_PROBLEM_THREE

ROOT = Path(__file__).resolve().parents[2]


def _machine() -> str:
    cpu = cpu_model()
    load = os.getloadavg() if hasattr(os, "getloadavg") else ("?",)
    return f"{cpu}, {os.cpu_count()} cores, load average {load[0]:.2f} at the end"


def bench_study(args: argparse.Namespace) -> None:
    from paretogait import Study, open_study

    study = Study.from_file(args.study, out=args.out, resume=args.resume)
    t0 = time.perf_counter()
    summary = study.run(progress=None)  # one line per stored evaluation when not on a terminal
    wall = time.perf_counter() - t0
    st = open_study(study.path)
    cols = st.columns
    n_new = summary.n_new + summary.n_new_anchors
    search = st.rows("search")
    failed = int(np.sum(cols["state"][search] != "COMPLETE"))
    anchors = st.rows("anchor")
    print(f"study: {args.study}  file: {study.path}")
    print(f"wall time: {wall:.1f} s ({wall / 60:.1f} min; target < 20 min on 2 cores)")
    print(f"lower-level solves in this run: {n_new} ({summary.n_new_anchors} anchor, "
          f"{summary.n_new} search); in the file: {len(anchors)} anchor, {len(search)} search")
    print(f"normalisation: {st.normalization_source or '?'}")
    print(f"failed search solves: {failed} of {len(search)} "
          f"({100 * failed / max(len(search), 1):.1f} %; target < 5 %)")
    print(f"solves per minute: {n_new / (wall / 60):.2f}")
    solve_times = cols["wall_time"][search]
    if len(solve_times):
        print(f"search solve time: median {np.median(solve_times):.1f} s, "
              f"max {solve_times.max():.1f} s, sum {solve_times.sum():.0f} s")
    best = st.best()
    if best is not None:
        labels = ", ".join(st.metric_labels)
        print(f"best: evaluation {best.eval_id} w = {np.round(best.w, 4).tolist()} dev = "
              f"{best.dev:.3f} ({labels} = {np.round(best.deviations, 3).tolist()})")
        n = len(st.objective_names)
        eq = [r for r in search if np.allclose(cols["w"][r], 1.0 / n)]
        if eq:
            d = cols["deviations"][eq[0]]
            print(f"equal weights: evaluation {cols['eval_id'][eq[0]]} dev = {d.sum():.3f} "
                  f"({labels} = {np.round(d, 3).tolist()})")
    stop = getattr(study.built.search, "stop_reason_", "")
    print(f"search stopped: {stop or '?'}")
    print(f"machine: {_machine()}")


TOY = """
[study]
name = "storage_scale"
seed = 0

""" + TOY_PROBLEM_THREE + """
[solver]
name = "toy_analytic"

[search]
name = "fixed"
weights = {weights}

[normalization]
kind = "fixed"
utopia = [0.0, 0.0, 0.0]
nadir = [2.0, 2.0, 2.0]

[reference]
path = "{reference}"

[[reference.metrics]]
name = "rms_sd"
label = "dev_a"
quantities = ["toy_x0"]

[[reference.metrics]]
name = "rms_sd"
label = "dev_b"
quantities = ["toy_x1"]

[executor]
kind = "serial"
"""


def bench_storage(args: argparse.Namespace) -> None:
    from paretogait import Study, open_study
    from paretogait.interfaces import Normalization
    from paretogait.records import Evaluation, SolveResult, Trajectory
    from paretogait.storage import StudyStore

    rng = np.random.default_rng(0)
    W = rng.dirichlet(np.ones(3), size=args.n)
    tmp = Path(tempfile.mkdtemp(prefix="bench_storage_"))
    toml = tmp / "scale.toml"
    toml.write_text(TOY.format(weights=np.round(W, 15).tolist(),
                               reference=ROOT / "data" / "references" / "toy_twin.csv"))
    study = Study.from_file(toml, out=tmp / "scale.h5")
    b = study.built
    W = np.array(b.search.W_)  # the weights as the study parses them (identical keys)
    path = tmp / "scale.h5"
    store = StudyStore.create(path, study_text=b.spec.source_text, study_name="storage_scale",
                              objective_names=b.problem.objective_names(),
                              metric_labels=b.metric_labels, plugins=b.plugins,
                              problem_token=b.problem.token,
                              reference_sha256=b.reference_sha256)
    store.write_normalization(Normalization(np.zeros(3), np.full(3, 2.0)), kind="fixed")
    percent = np.linspace(0, 100, 101)
    t_last = 0.0
    t0 = time.perf_counter()
    for i, w in enumerate(W):
        x = rng.uniform(0, 1, 2)
        F = rng.uniform(0, 1, 3)
        info = {f"dev.m{k // 4}.q{k % 10}.f{k % 4}": float(rng.uniform()) for k in range(40)}
        traj = Trajectory(time=np.linspace(0, 1, 51), signals={"x": rng.uniform(0, 1, (2, 51))},
                          distance=1.0, labels={"x": ("x0", "x1"), "curve": ("x0", "x1")},
                          units={"x": "1", "curve": "1"}, percent=percent,
                          cycle={"curve": rng.uniform(0, 1, (2, 101))})
        res = SolveResult("COMPLETE", F, F_norm=F / 2, iterations=10, trajectory=traj,
                          solution={"x": x, "lam_g": rng.uniform(0, 1, args.solution_size)},
                          info=info)
        ev = Evaluation(i, w, res, rng.uniform(0, 5, 2), "search", "bench", i)
        if i == max(args.n - 200, 0):
            t_last = time.perf_counter()
        store.append(ev)
    t_append = time.perf_counter() - t0
    t_last = time.perf_counter() - t_last
    store.close()
    size = path.stat().st_size / 1e6
    print(f"study file: {args.n} evaluations, solution {args.solution_size} floats each, "
          f"{size:.0f} MB ({path})")
    print(f"append: all {args.n} in {t_append:.1f} s; the last {min(200, args.n)} in {t_last:.2f} s "
          f"({1000 * t_last / min(200, args.n):.1f} ms per append)")
    t0 = time.perf_counter()
    summary = Study.from_file(toml, out=path, resume=True).run(progress=False)
    t_resume = time.perf_counter() - t0
    assert summary.n_new == 0 and summary.n_evaluations == args.n, summary
    print(f"resume (--resume of the finished study: nothing solved): {t_resume:.2f} s")
    t0 = time.perf_counter()
    st = open_study(path)
    print(f"open_study: {time.perf_counter() - t0:.2f} s ({st.n} rows, "
          f"deviation front {len(st.pareto_deviation)})")
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "paretogait", "study", "show", str(path),
                           "--limit", "20"], capture_output=True, text=True, check=False)
    print(f"paretogait study show: {time.perf_counter() - t0:.2f} s (exit {proc.returncode})")
    print(f"machine: {_machine()}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    s = sub.add_parser("study")
    s.add_argument("study", nargs="?", default=str(ROOT / "studies" / "walking_hierarchical.toml"))
    s.add_argument("--out", default=None)
    s.add_argument("--resume", action="store_true")
    g = sub.add_parser("storage")
    g.add_argument("--n", type=int, default=2000)
    g.add_argument("--solution-size", type=int, default=6000)
    args = ap.parse_args()
    if args.what == "study":
        bench_study(args)
    else:
        bench_storage(args)


if __name__ == "__main__":
    main()
