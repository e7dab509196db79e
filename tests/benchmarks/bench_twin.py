"""Twin experiments at full size: does a search recover the hidden weights? (run on demand)

    python tests/benchmarks/bench_twin.py STUDY.toml --w-star 0.2 0.3 0.5 [--out S.h5]
        [--inactive 0 1] [--resume]

Runs a twin study (``studies/twin_walking*.toml``: a reference the project
predicted itself at hidden weights ``w*``) through ``Study.run`` and prints
wall time, lower-level solves (new in this run, failed), the search's stop
reason, the best evaluation (``StoredStudy.best()``: its weights and
deviation ``dev``), and how far it is from ``w*``:

* ``L1``: ``sum |w - w*|``, the issue's figure (target <= 0.1);
* with ``--inactive I J ...`` (objectives that are never an active term of
  the weighted Chebyshev max, so that weight moved among them does not
  change the walk; seed 000's soft-max and arm activations): ``L1 to the
  flat set``, the L1 distance from the best to the nearest ``w`` that
  predicts ``w*``'s walk for that reason (``w*``'s other weights, the same
  sum over ``inactive``), the error in what the data can identify; and the
  ratio ``w_i / (w_i + w_j)`` of the first two other objectives.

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


def l1_to_flat_set(w: np.ndarray, w_star: np.ndarray, inactive: list[int]) -> float:
    """``min |w - v|_1`` over simplex points ``v`` that agree with ``w*`` but in ``inactive``.

    The weights of objectives that are never an active term of the weighted
    Chebyshev max can be traded among themselves without changing the walk:
    every ``v`` with ``v_k = w*_k`` outside ``inactive`` (and so the same sum
    over ``inactive``) predicts ``w*``'s walk.  The nearest such ``v`` matches
    ``w`` inside ``inactive`` as far as their sum allows.
    """
    active = [k for k in range(len(w)) if k not in inactive]
    return float(np.abs(w[active] - w_star[active]).sum()
                 + abs(w[inactive].sum() - w_star[inactive].sum()))


def main(argv: list[str] | None = None) -> None:
    from paretogait import Study, open_study

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("--w-star", type=float, nargs="+", required=True)
    ap.add_argument("--inactive", type=int, nargs="*", default=None)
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
    if args.inactive:
        inactive = list(args.inactive)
        print(f"L1 distance of the best to the flat set (w*'s weights but in {inactive}, "
              f"the same sum there): {l1_to_flat_set(w, w_star, inactive):.4f}")
        i, j = [k for k in range(len(w)) if k not in inactive][:2]
        print(f"w{i + 1} / (w{i + 1} + w{j + 1}): best {w[i] / (w[i] + w[j]):.4f}, "
              f"w* {w_star[i] / (w_star[i] + w_star[j]):.4f}")
    print(f"machine: {_machine()}")


if __name__ == "__main__":
    main()
