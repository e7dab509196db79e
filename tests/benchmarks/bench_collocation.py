"""Cold and warm solve times of the collocation solver on one core (run on demand).

    taskset -c 1 env OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python tests/benchmarks/bench_collocation.py [--mesh-intervals 50] [--delta 0.1] \\
        [--utopia ... --nadir ...] [--no-cache | --cache-dir DIR]
        [--ipopt NAME=VALUE ...] [--ipopt-warm NAME=VALUE ...]

Prints, for the study's walking problem (``studies/walking_collocation.toml``),
wall and CPU time (``time.process_time``; IPOPT's from CasADi's own
``t_wall``/``t_proc`` statistics) of:

1. the anchor solves (one weighted-sum solve of each raw objective), time and
   IPOPT iterations each, unless ``--utopia``/``--nadir`` are given.  A study
   needs them once, for its normalisation (they are stored in the study file);
2. the COLD solve: from reading the study file (``load_study_file`` +
   ``build_study``) to the converged solution, with the study's weights and
   the anchors' normalisation, the NLP build included and split from IPOPT's
   own time, then the WARM re-solve after a change of the weights by
   ``--delta`` (w_1 up by delta, w_3..w_n down by delta/(n-2) each: [0.35,
   0.25, 0.2, 0.2] from equal weights), warm-started from the cold solution's
   primal and dual values, as the study runner does from the nearest
   evaluated weights.  By default with an empty persistent cache (a new
   temporary folder): the node derivatives are evaluated on CasADi's virtual
   machine while they compile in the background;
3. (not with ``--no-cache``) the same again after the background compile
   finished: cold and warm "with the persistent cache", in the same process
   (worker cache cleared, study file read again), and the relative difference
   of the two optima.

Targets printed beside the figures: cold < 60 s, warm < 10 s (issue 15 asks for
cold < 15 s with an empty cache, < 12 s with it, warm < 1 s).

``--profile FILE`` wraps the first cold solve in cProfile (written to FILE, top
entries printed); ``--print-level 5`` makes IPOPT print its iterations and its
timing statistics (function evaluations against IPOPT's internals).
"""

from __future__ import annotations

import os

# One BLAS/OpenMP thread, as the study runner gives its workers; set before
# numpy and CasADi are imported.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import cProfile
import datetime
import glob
import platform
import pstats
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from machine import cpu_model  # tests/benchmarks/machine.py, beside this script

ROOT = Path(__file__).resolve().parents[2]
TARGET_COLD_S = 60.0
TARGET_WARM_S = 10.0


def _ipopt_version(casadi_dir: str) -> str:
    libs = sorted(glob.glob(os.path.join(casadi_dir, "libipopt.so.*.*")))
    return libs[-1].rsplit("libipopt.so.", 1)[1] if libs else "? (bundled with CasADi)"


def machine_facts() -> dict[str, str]:
    import casadi as ca

    try:
        affinity = sorted(os.sched_getaffinity(0))
    except AttributeError:
        affinity = []
    return {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "cpu": cpu_model(),
        "cores (machine)": str(os.cpu_count()),
        "cores (this process)": f"{len(affinity)} {affinity}",
        "threads": " ".join(f"{v}={os.environ.get(v, '')}"
                            for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "casadi": ca.__version__,
        "ipopt": _ipopt_version(os.path.dirname(ca.__file__)),
    }


def load(study: Path, overrides: dict[str, Any]) -> Any:
    """Read and build the study, with solver settings overridden from the command line."""
    from paretogait.config import load_study_file
    from paretogait.runner import build_study

    return build_study(load_study_file(study).with_solver_settings(**overrides))


def changed_weights(w: np.ndarray, delta: float) -> np.ndarray:
    """``w`` with ``w_1 + delta`` and ``delta`` taken in equal parts from ``w_3..w_n``."""
    n = w.size
    out = w.copy()
    out[0] += delta
    rest = slice(2, n) if n > 2 else slice(1, n)
    out[rest] -= delta / len(range(n)[rest])
    if np.any(out < 0):
        raise SystemExit(f"--delta {delta} gives negative weights {out.tolist()}")
    return out


def profiled_solve(solver: Any, *args: Any, **kwargs: Any) -> tuple[Any, dict[str, float], Any]:
    """``solver.solve(...)`` under cProfile, and where its time went.

    The solver's Python code makes a few hundred calls per solve, so the
    profiler costs next to nothing here.  ``casadi`` is the time inside CasADi
    Function calls (the IPOPT call, a few objective evaluations), ``setup``
    the time creating IPOPT instances inside the solve (the warm-start one on
    the first warm solve of a process).  The solver's own ``t_solver`` is not
    used: CasADi records no timings with ``print_time`` off.
    """
    prof = cProfile.Profile()
    prof.enable()
    try:
        res = solver.solve(*args, **kwargs)
    finally:
        prof.disable()
    split = {"casadi": 0.0, "setup": 0.0}
    for (path, _line_no, func), (_cc, _nc, _tt, ct, _callers) in pstats.Stats(prof).stats.items():
        if func == "<built-in method casadi._casadi.Function_call>":
            split["casadi"] += ct
        elif func in ("_build", "_warm_solver") and "collocation" in path:
            split["setup"] += ct
    return res, split, prof


def _target(value: float, target: float) -> str:
    return f"(target < {target:.0f} s: {'met' if value < target else 'NOT met'})"


def _line(label: str, res: Any, split: dict[str, float]) -> None:
    it = res.iterations
    print(f"  {label:<30} {res.wall_time:7.2f} s  {it:4d} it  IPOPT {split['casadi']:6.2f} s "
          f"({1e3 * split['casadi'] / max(it, 1):.0f} ms/it)  {res.status}", flush=True)


def anchors(solver: Any, problem: Any, seed: int) -> Any:
    """The anchor solves (as the study runner does them) and their normalisation."""
    from paretogait import registry
    from paretogait.interfaces import Normalization
    from paretogait.runner import weight_seed

    n = problem.n_obj
    ws = registry.create("scalarizations", "weighted_sum", {}, where="normalization")
    anchor_problem = replace(problem, scalarization=ws, normalization=Normalization.identity(n),
                             token=problem.token + ":anchor")
    print("\n1. anchor solves (weighted sum, raw objectives; once per study, for the "
          "normalisation; stored in the study file)")
    t = time.perf_counter()
    tr = solver.transcription(anchor_problem)
    print(f"  {'NLP build (anchor NLP)':<30} {time.perf_counter() - t:7.2f} s  "
          f"n_var {tr.n_var}, n_g {tr.lbg.size}")
    F = []
    names = problem.objective_names()
    for i in range(n):
        w = np.eye(n)[i]
        res, split, _ = profiled_solve(solver, anchor_problem, w, seed=weight_seed(seed, w),
                                       normalize=False)
        _line(f"anchor {i} ({names[i]})", res, split)
        if res.state != "COMPLETE":
            raise SystemExit(f"anchor {i} failed: {res.message}")
        F.append(np.asarray(res.F, dtype=float))
    A = np.array(F)
    return Normalization(utopia=A.min(axis=0), nadir=A.max(axis=0))


def _ipopt(solver_fn: Any) -> dict[str, float]:
    """IPOPT's own wall and CPU times (CasADi's ``record_time`` statistics) of the last solve."""
    st = solver_fn.stats()
    return {k: float(st.get(k, 0.0)) for k in (
        "t_wall_total", "t_proc_total", "t_proc_nlp_hess_l", "t_proc_nlp_jac_g", "t_proc_nlp_g")}


def _wait_for_compiles(folder: Path, timeout: float = 600.0) -> float:
    """Wait until no background compile of the cache holds a lock; returns the seconds waited."""
    t = time.perf_counter()
    while any(folder.rglob("*.lock")) and time.perf_counter() - t < timeout:
        time.sleep(0.5)
    return time.perf_counter() - t


def cold_and_warm(label: str, study: Path, overrides: dict[str, Any], norm: Any, seed: int,
                  delta: float, profile: Path | None) -> tuple[dict[str, float], bool]:
    """One cold solve (file to solution, worker cache cleared) and one warm re-solve."""
    from paretogait.cache import clear_worker_cache
    from paretogait.runner import weight_seed

    clear_worker_cache()  # the NLP build is part of a cold solve
    # under --profile, the load and the NLP build are profiled too (their many
    # Python calls make the profiler cost something there, so not by default)
    build_prof = cProfile.Profile() if profile else None
    t0, c0 = time.perf_counter(), time.process_time()
    if build_prof:
        build_prof.enable()
    b = load(study, overrides)
    b.problem.normalization = norm
    t1, c1 = time.perf_counter(), time.process_time()
    tr = b.solver.transcription(b.problem)  # transcription + nlpsol
    if build_prof:
        build_prof.disable()
    t2, c2 = time.perf_counter(), time.process_time()
    n = b.n_obj
    w0 = np.asarray(b.spec.search.params.get("weights", [[1.0 / n] * n])[0], dtype=float)
    cold, _split, solve_prof = profiled_solve(b.solver, b.problem, w0, seed=weight_seed(seed, w0))
    t3, c3 = time.perf_counter(), time.process_time()
    cold_fn = b.solver._cached(b.problem)["cold"]
    ip = _ipopt(cold_fn)
    it = max(cold.iterations, 1)
    reg = np.asarray(cold_fn.stats().get("iterations", {}).get("regularization_size", []))
    print(f"\n{label}: COLD solve, w = {w0.tolist()}, {b.spec.scalarization.name}, "
          f"N = {tr.N} {tr.scheme}, n_var {tr.n_var}, n_g {tr.lbg.size}, "
          f"node derivatives: {tr.sources.get('node', '?')}")
    print(f"  {'':<30} {'wall':>8} {'CPU':>8}")
    print(f"  {'total (file to solution)':<30} {t3 - t0:7.2f}s {c3 - c0:7.2f}s  {cold.iterations:4d} it"
          f"  {cold.status}  {_target(t3 - t0, TARGET_COLD_S)}")
    print(f"  {'  load + build_study':<30} {t1 - t0:7.2f}s {c1 - c0:7.2f}s")
    print(f"  {'  NLP build (set-up)':<30} {t2 - t1:7.2f}s {c2 - c1:7.2f}s")
    print(f"  {'  IPOPT':<30} {ip['t_wall_total']:7.2f}s {ip['t_proc_total']:7.2f}s  "
          f"({1e3 * ip['t_proc_total'] / it:.0f} ms CPU per iteration; Hessian "
          f"{ip['t_proc_nlp_hess_l']:.2f} s, Jacobian {ip['t_proc_nlp_jac_g']:.2f} s, "
          f"g {ip['t_proc_nlp_g']:.2f} s)")
    print(f"  {'  guess + trajectory (Python)':<30} {t3 - t2 - ip['t_wall_total']:7.2f}s")
    print(f"  iterations with a Hessian regularisation (inertia correction): {int((reg > 0).sum())}")
    fig = {"cold_wall": t3 - t0, "cold_cpu": c3 - c0, "build_wall": t2 - t1, "build_cpu": c2 - c1,
           "load_wall": t1 - t0, "ipopt_wall": ip["t_wall_total"], "ipopt_cpu": ip["t_proc_total"],
           "it": cold.iterations}
    if cold.state != "COMPLETE":
        print(f"cold solve failed: {cold.message}")
        return fig, False
    print(f"  F {np.asarray(cold.F).tolist()}")
    p_vec = np.concatenate([w0, np.asarray(norm.utopia, float), np.asarray(norm.span, float)])
    f_obj = float(tr.derivatives["grad_f"](cold.solution["V"], p_vec)[0])
    print(f"  scalarised objective f {f_obj:.10g}")
    print(f"  F_norm {np.round(cold.F_norm, 4).tolist()}, "
          f"half cycle {cold.info.get('half_cycle_duration', float('nan')):.3f} s")
    fig["F"] = np.asarray(cold.F, dtype=float)

    w1 = changed_weights(w0, delta)
    tw, cw = time.perf_counter(), time.process_time()
    warm, _wsplit, _ = profiled_solve(b.solver, b.problem, w1, warm_start=cold,
                                     seed=weight_seed(seed, w1))
    tw, cw = time.perf_counter() - tw, time.process_time() - cw
    wip = _ipopt(b.solver._cached(b.problem)["warm"])
    wsrc = b.solver._cached(b.problem)["tr"].sources.get("node", "?")
    print(f"  WARM re-solve, w = {np.round(w1, 6).tolist()} (change {delta}), from the cold solution"
          f"; node derivatives: {wsrc}"
          f"{' (the compile finished: rebuilt before this solve)' if wsrc != tr.sources.get('node') else ''}")
    print(f"  {'total':<30} {tw:7.2f}s {cw:7.2f}s  {warm.iterations:4d} it  {warm.status}  "
          f"{_target(tw, TARGET_WARM_S)}")
    print(f"  {'  IPOPT':<30} {wip['t_wall_total']:7.2f}s {wip['t_proc_total']:7.2f}s")
    if warm.state == "COMPLETE":
        print(f"  F_norm {np.round(warm.F_norm, 4).tolist()}")
    fig.update({"warm_wall": tw, "warm_cpu": cw, "warm_it": warm.iterations})
    if build_prof and profile:
        stats = pstats.Stats(build_prof, stream=sys.stdout)
        stats.add(solve_prof)
        stats.dump_stats(str(profile))
        print(f"\ncProfile of the cold solve (load, NLP build, solve) -> {profile}")
        stats.sort_stats("tottime").print_stats(12)
        stats.sort_stats("cumulative").print_stats(25)
    return fig, warm.state == "COMPLETE"


def _patch_ipopt(pairs: list[str], ap: argparse.ArgumentParser, instance: str = "collocation") -> None:
    """Add IPOPT options to one of the solver's ``nlpsol`` instances (an experiment, not a setting).

    ``instance``: ``"collocation"`` (the cold solves) or ``"collocation_warm"`` (the warm ones).
    """
    import casadi as ca

    extra: dict[str, Any] = {}
    for pair in pairs:
        name, sep, raw = pair.partition("=")
        if not sep or not name:
            ap.error(f"--ipopt needs NAME=VALUE; got {pair!r}")
        try:
            value: Any = int(raw)
        except ValueError:
            try:
                value = float(raw)
            except ValueError:
                value = raw
        extra[f"ipopt.{name}"] = value
    original = ca.nlpsol

    def nlpsol(name: str, plugin: str, nlp: Any, opts: dict[str, Any]) -> Any:
        if name == instance:
            opts = {**opts, **extra}
        return original(name, plugin, nlp, opts)

    ca.nlpsol = nlpsol
    print(f"extra IPOPT options of the {'warm' if instance.endswith('warm') else 'cold'} solves: {extra}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--study", type=Path, default=ROOT / "studies" / "walking_collocation.toml")
    ap.add_argument("--mesh-intervals", type=int, default=50)
    ap.add_argument("--scheme", choices=("trapezoidal", "hermite_simpson"), default=None,
                    help="default: the study's")
    ap.add_argument("--delta", type=float, default=0.1, help="weight change of the warm re-solve")
    ap.add_argument("--print-level", type=int, default=None,
                    help="IPOPT print level (5 adds its timing statistics)")
    ap.add_argument("--profile", type=Path, default=None,
                    help="write a cProfile of the (first) cold solve to this file")
    ap.add_argument("--utopia", type=float, nargs="+", default=None,
                    help="skip the anchor solves: the normalisation's utopia (with --nadir), "
                         "as printed by an earlier run")
    ap.add_argument("--nadir", type=float, nargs="+", default=None)
    ap.add_argument("--cache-dir", type=Path, default=None,
                    help="persistent cache folder (default: a new, empty temporary folder, "
                         "removed at the end)")
    ap.add_argument("--ipopt", action="append", default=[], metavar="NAME=VALUE",
                    help="extra IPOPT option of the cold solves (repeatable), e.g. bound_push=1e-3: "
                         "the iteration experiments of docs/collocation.md")
    ap.add_argument("--ipopt-warm", action="append", default=[], metavar="NAME=VALUE",
                    help="extra IPOPT option of the warm re-solves (repeatable), e.g. mu_init=1e-8")
    ap.add_argument("--no-cache", action="store_true",
                    help="no persistent cache: one cold solve, derivatives on CasADi's VM")
    args = ap.parse_args(argv)
    if args.ipopt:
        _patch_ipopt(args.ipopt, ap)
    if args.ipopt_warm:
        _patch_ipopt(args.ipopt_warm, ap, "collocation_warm")

    import tempfile

    tmp = None
    if args.no_cache:
        os.environ["PARETOGAIT_CACHE"] = "off"
    else:
        os.environ["PARETOGAIT_CACHE"] = "on"
        if args.cache_dir is None:
            tmp = tempfile.TemporaryDirectory(prefix="paretogait-bench-cache-")
            args.cache_dir = Path(tmp.name)
        os.environ["PARETOGAIT_CACHE_DIR"] = str(args.cache_dir)
    try:
        return _main(args, ap)
    finally:
        if tmp is not None:
            _wait_for_compiles(Path(tmp.name))
            tmp.cleanup()


def _main(args: argparse.Namespace, ap: argparse.ArgumentParser) -> int:
    from paretogait.interfaces import Normalization

    overrides: dict[str, Any] = {"mesh_intervals": args.mesh_intervals}
    if args.scheme:
        overrides["scheme"] = args.scheme
    if args.print_level is not None:
        overrides["print_level"] = args.print_level

    print("machine")
    for k, v in machine_facts().items():
        print(f"  {k:<22} {v}")
    try:
        if len(os.sched_getaffinity(0)) > 1:
            print("  WARNING: more than one core; run under `taskset -c <core>` for one-core figures")
    except AttributeError:
        pass
    try:
        print(f"  {'load average':<22} {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    except OSError:
        pass
    print(f"  {'persistent cache':<22} "
          f"{'off' if args.no_cache else args.cache_dir}")

    # ------------------------------------------------------------ anchors
    b = load(args.study, overrides)
    solver, problem = b.solver, b.problem
    n = b.n_obj
    seed = b.spec.study.seed
    print(f"\nstudy {args.study} ({b.spec.study.name}): solver {solver.get_params()}")
    if args.utopia is not None or args.nadir is not None:
        if args.utopia is None or args.nadir is None or not len(args.utopia) == len(args.nadir) == n:
            ap.error(f"--utopia and --nadir need {n} values each")
        norm = Normalization(utopia=np.array(args.utopia), nadir=np.array(args.nadir))
        print("\n1. anchor solves: skipped (--utopia/--nadir given)")
    else:
        norm = anchors(solver, problem, seed)
    print(f"  utopia {' '.join(repr(float(x)) for x in norm.utopia)}\n"
          f"  nadir  {' '.join(repr(float(x)) for x in norm.nadir)}")
    del b, solver, problem

    label = "2. no persistent cache" if args.no_cache else "2. persistent cache as found"
    first, ok = cold_and_warm(label, args.study, overrides, norm, seed, args.delta, args.profile)
    if args.no_cache or not ok:
        return 0 if ok else 1
    waited = _wait_for_compiles(args.cache_dir)
    print(f"\n(waited {waited:.1f} s for the background compile of the node derivatives)")
    second, ok = cold_and_warm("3. with the persistent cache", args.study, overrides, norm, seed,
                               args.delta, None)
    if ok and "F" in first and "F" in second:
        rel = np.abs(second["F"] - first["F"]) / np.maximum(np.abs(first["F"]), 1e-12)
        print(f"\n  F relative difference between 2 and 3: max {rel.max():.2e}")
    print("\nsummary (wall / CPU, s): cold | build | IPOPT | it | warm")
    for name, f in (("2", first), ("3", second)):
        print(f"  {name}: {f['cold_wall']:.2f} / {f['cold_cpu']:.2f} | {f['build_wall']:.2f} / "
              f"{f['build_cpu']:.2f} | {f['ipopt_wall']:.2f} / {f['ipopt_cpu']:.2f} | {f['it']} | "
              f"{f.get('warm_wall', float('nan')):.2f} / {f.get('warm_cpu', float('nan')):.2f}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
