"""Twin experiments at full size: does a search recover the hidden weights? (run on demand)

    python tests/benchmarks/bench_twin.py STUDY.toml --w-star 0.2 0.3 0.5 [--out S.h5]
        [--active 0 1 2] [--resume]

Runs a twin study (``studies/twin_walking*.toml``: a reference the project
predicted itself at hidden weights ``w*``) through ``Study.run`` and prints
wall time, lower-level solves (new in this run, failed), the search's stop
reason, the best evaluation (``StoredStudy.best()``: its weights and
deviation ``dev``), and how far it is from ``w*``:

* ``L1``: ``sum |w - w*|``, the issue's figure (target <= 0.1);
* with ``--active I J ...`` (the objectives that are active terms of the
  weighted Chebyshev max at ``w*``; the others are never active, so their
  weights do not change the walk): every ``w`` whose active weights are
  proportional to ``w*``'s predicts the same walk as ``w*``.  Printed: the
  active weights' ratios of the best against ``w*``'s, and ``L1 to the flat
  set``, the L1 distance from the best to the nearest such ``w`` (a linear
  programme), the error in what the data can identify.

The study's own file is kept (``--out``), so ``paretogait study show`` can
list every evaluation afterwards.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "benchmarks"))

from bench_hierarchical import _machine


def l1_to_flat_set(w: np.ndarray, w_star: np.ndarray, active: list[int]) -> float:
    """``min |w - v|_1`` over simplex points ``v`` whose ``active`` weights are ``t w*_active``.

    Variables ``v`` (n), ``t`` and ``e`` (n, ``e >= |w - v|``); minimise ``sum e``
    subject to ``sum v = 1``, ``v >= 0``, ``v_active = t w*_active``, ``t >= 0``.
    """
    from scipy.optimize import linprog

    n = len(w)
    nv = 2 * n + 1  # v, t, e
    c = np.concatenate([np.zeros(n + 1), np.ones(n)])
    A_ub, b_ub = [], []
    for i in range(n):
        row = np.zeros(nv)
        row[i], row[n + 1 + i] = 1.0, -1.0  # v_i - e_i <= w_i
        A_ub.append(row)
        b_ub.append(w[i])
        row = np.zeros(nv)
        row[i], row[n + 1 + i] = -1.0, -1.0  # -v_i - e_i <= -w_i
        A_ub.append(row)
        b_ub.append(-w[i])
    A_eq, b_eq = [np.concatenate([np.ones(n), np.zeros(n + 1)])], [1.0]
    for i in active:
        row = np.zeros(nv)
        row[i], row[n] = 1.0, -w_star[i]
        A_eq.append(row)
        b_eq.append(0.0)
    res = linprog(c, A_ub=np.array(A_ub), b_ub=b_ub, A_eq=np.array(A_eq), b_eq=b_eq,
                  bounds=[(0, None)] * nv, method="highs")
    if not res.success:
        raise RuntimeError(res.message)
    return float(res.fun)


def main(argv: list[str] | None = None) -> None:
    from paretogait import Study, open_study

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("--w-star", type=float, nargs="+", required=True)
    ap.add_argument("--active", type=int, nargs="*", default=None)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--resume", action="store_true")
    args = ap.parse_args(argv)
    w_star = np.asarray(args.w_star, dtype=float)

    study = Study.from_file(args.study, out=args.out, resume=args.resume)
    t0 = time.perf_counter()
    summary = study.run(progress=None)
    wall = time.perf_counter() - t0
    st = open_study(study.path)
    cols = st.columns
    search = st.rows("search")
    failed = int(np.sum(cols["state"][search] != "COMPLETE"))
    best = st.best()
    print(f"study: {args.study}  file: {study.path}")
    print(f"wall time: {wall:.1f} s ({wall / 60:.1f} min)")
    print(f"lower-level solves in this run: {summary.n_new + summary.n_new_anchors} "
          f"({summary.n_new_anchors} anchor, {summary.n_new} search); in the file: "
          f"{len(search)} search, {failed} failed")
    times = cols["wall_time"][search]
    print(f"search solve time: median {np.median(times):.1f} s, max {np.max(times):.1f} s, "
          f"sum {np.sum(times):.0f} s")
    print(f"search stopped: {getattr(study.built.search, 'stop_reason_', '') or '?'}")
    if best is None:
        print("no completed evaluation")
        return
    w = np.asarray(best.w, dtype=float)
    print(f"best: evaluation {best.eval_id} w = {np.round(w, 4).tolist()} dev = {best.dev:.4f}")
    print(f"w* = {w_star.tolist()}: L1 distance of the best {np.abs(w - w_star).sum():.4f} "
          f"(target <= 0.1)")
    at = [i for i in range(len(search)) if np.allclose(cols["w"][search[i]], w_star, atol=1e-9)]
    if at:
        print(f"dev at w* itself (asked by the search): "
              f"{float(np.sum(cols['deviations'][search[at[0]]])):.4f}")
    if args.active:
        a = list(args.active)
        ratio = w[a] / w[a].sum()
        ratio_star = w_star[a] / w_star[a].sum()
        print(f"active weights {a}, normalised: best {np.round(ratio, 4).tolist()}, "
              f"w* {np.round(ratio_star, 4).tolist()} (L1 {np.abs(ratio - ratio_star).sum():.4f})")
        print(f"L1 distance of the best to the flat set (every w predicting w*'s walk): "
              f"{l1_to_flat_set(w, w_star, a):.4f}")
    print(f"machine: {_machine()}")


if __name__ == "__main__":
    main()
