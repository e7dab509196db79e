"""One row of docs/physiology.md: a study's prediction with one model or solver change (run on demand).

    python tests/benchmarks/physiology_variant.py TAG [--study walking_collocation.toml]
        [--param SECTION:KEY=VALUE ...] [--solver KEY=JSON ...] [--model KEY=JSON ...] [--out DIR]
        [--weights W1,W2,...] [--reference PATH] [--warm-from SOLUTION.npz] [--solution NEW.npz]

``--param`` replaces the line ``KEY = ...`` of ``[SECTION]`` in a copy of
``data/models/gait2d/parameters.toml`` (VALUE as TOML text), used as the
model's ``parameter_file``; ``--solver`` updates a ``[solver]`` setting and
``--model`` a ``[model]`` one (e.g. ``--model 'contact="falisse2019"'``);
``--weights`` replaces the first weight vector (e.g. ``0,0,0,1``: one
objective); ``--reference`` the study's ``[reference] path`` (its guess and
metrics; the figures stay against Hamner 4 m/s for running); ``--utopia`` and
``--nadir`` (comma-separated) other anchors, e.g. a study's own; ``--warm-from`` a
solution file (``paretogait study export F.h5 --solution FILE.npz``): the solve starts
from it, at its weights unless ``--weights`` (the variant must keep the problem's
variables, e.g. a bound, a parameter or a weight, so that the solution fits);
``--solution NEW.npz`` writes the solve's solution as a solution file of the
variant's problem (evaluation id -1, the command line as its source), which a
study of the same problem can start from (``[study] warm_start_from``).
Solves the study's first weight vector with the fixed anchors of
``tests/solvers/test_gait_physiology.py`` (a study with a fixed normalisation of its
own, e.g. Falisse et al. 2019's formulation: that one) and prints the issue-12 criteria
and figures (``paretogait.physiology``) against the study's reference for
walking and against Hamner 2013 at 4 m/s for running; writes
``DIR/TAG.json`` (figures) and ``DIR/TAG.npz`` (the full cycle).

Examples (the rows of docs/physiology.md)::

    python tests/benchmarks/physiology_variant.py knee0 --param "coordinates.knee_angle:range=[-2.0944, 0.0]"
    python tests/benchmarks/physiology_variant.py tilt --param "gait:pelvis_tilt_range=[-0.05114, 0.06807]"
    python tests/benchmarks/physiology_variant.py softE --param "contact:stiffness=3067776.0"
    python tests/benchmarks/physiology_variant.py minact05 --solver min_activation=0.05
    python tests/benchmarks/physiology_variant.py base                      # the study as committed
    python tests/benchmarks/physiology_variant.py pen10 --solver grf_penalty=10
    python tests/benchmarks/physiology_variant.py fal19 --model 'contact="falisse2019"'
    python tests/benchmarks/physiology_variant.py run_pen10_l25 --study running_collocation.toml \\
        --solver grf_penalty=10 --solver grf_limit=2.5
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "solvers"))

from test_gait_physiology import NADIR, RUN_NADIR, RUN_UTOPIA, UTOPIA

from paretogait.physiology import human_figures, running_criteria, walking_criteria


def variant_parameters(edits: list[str], folder: Path) -> Path:
    """A copy of the gait2d parameter file with ``SECTION:KEY=VALUE`` line replacements."""
    text = (ROOT / "data" / "models" / "gait2d" / "parameters.toml").read_text()
    for edit in edits:
        where, value = edit.split("=", 1)
        section, key = where.split(":", 1)
        head = re.search(rf"^\[{re.escape(section)}\]\s*$", text, flags=re.MULTILINE)
        if head is None:
            raise SystemExit(f"no section [{section}] in the parameter file")
        line = re.compile(rf"^{re.escape(key)}\s*=.*$", flags=re.MULTILINE)
        m = line.search(text, head.end())
        nxt = re.compile(r"^\[", flags=re.MULTILINE).search(text, head.end())
        if m is None or (nxt is not None and m.start() > nxt.start()):
            raise SystemExit(f"no key {key!r} in [{section}]")
        text = text[: m.start()] + f"{key} = {value}" + text[m.end():]
    out = folder / "parameters.toml"
    out.write_text(text)
    return out


def parser(description: str) -> argparse.ArgumentParser:
    """The command line of a variant (shared with ``corridor_diagnostic.py``)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("tag")
    ap.add_argument("--study", default="walking_collocation.toml")
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--solver", action="append", default=[])
    ap.add_argument("--model", action="append", default=[])
    ap.add_argument("--out", type=Path, default=Path("."))
    ap.add_argument("--reference", help="[reference] path instead of the study's (its guess and metrics)")
    ap.add_argument("--weights", help="comma-separated weights instead of the study's first vector")
    ap.add_argument("--utopia", help="comma-separated anchors instead of the fixed ones (e.g. a study's own)")
    ap.add_argument("--nadir", help="comma-separated anchors instead of the fixed ones (with --utopia)")
    ap.add_argument("--warm-from", type=Path, help="a solution file (study export --solution) to warm-start "
                    "from, at its weights unless --weights")
    ap.add_argument("--solution", type=Path, help="write the final solve's solution to this new solution "
                    "file (.npz, as study export --solution; a study of the same problem can start from it)")
    return ap


def build_variant(args: argparse.Namespace, folder: Path) -> tuple[Any, Any, np.ndarray]:
    """The study file with the variant's changes and the fixed anchors: ``(spec, built, w)``.

    ``folder`` receives the edited parameter file (it must outlive the build).
    """
    from paretogait.config import NormalizationSection, load_study_file
    from paretogait.runner import build_study

    running = "running" in args.study
    spec = load_study_file(ROOT / "studies" / args.study)
    u, n = (RUN_UTOPIA, RUN_NADIR) if running else (UTOPIA, NADIR)
    if (args.utopia is None) != (args.nadir is None):
        raise SystemExit("--utopia and --nadir go together")
    if args.utopia is not None:
        u, n = ([float(x) for x in v.split(",")] for v in (args.utopia, args.nadir))
    elif spec.normalization.kind == "fixed":  # the study's own fixed normalisation
        u, n = spec.normalization.utopia, spec.normalization.nadir
    spec = spec.model_copy(update={"normalization": NormalizationSection(kind="fixed", utopia=list(u),
                                                                         nadir=list(n))})
    if args.reference:
        spec = spec.model_copy(update={"reference": spec.reference.model_copy(update={"path": args.reference})})
    if args.solver:
        spec = spec.with_solver_settings(**{k: json.loads(v) for k, v in (s.split("=", 1) for s in args.solver)})
    if args.model:
        settings = {k: json.loads(v) for k, v in (s.split("=", 1) for s in args.model)}
        spec = spec.model_copy(update={"model": spec.model.model_copy(update=settings)})
    if args.param:
        path = variant_parameters(args.param, folder)
        spec = spec.model_copy(update={"model": spec.model.model_copy(update={"parameter_file": str(path)})})
    built = build_study(spec)
    built.search.start(built.n_obj, spec.study.seed)
    w = np.asarray(built.search.ask()[0], dtype=float)
    if args.weights:
        w = np.array([float(x) for x in args.weights.split(",")])
    return spec, built, w


def stored_start(args: argparse.Namespace, w: np.ndarray) -> tuple[np.ndarray, Any]:
    """``--warm-from``: the solution file's weights (unless ``--weights``) and its warm start;
    ``(w, None)`` without it."""
    if not args.warm_from:
        return w, None
    from paretogait.solution_file import read_solution_file

    stored = read_solution_file(args.warm_from)
    return (w if args.weights else stored.w), stored.warm_start()


def save_solution(args: argparse.Namespace, spec: Any, built: Any, w: np.ndarray, res: Any) -> None:
    """``--solution``: write ``res`` as a solution file of the variant's problem (evaluation id -1:
    made by this script, not by a study; the command line is its ``source``)."""
    if not args.solution:
        return
    from paretogait.solution_file import StoredSolution, write_solution_file

    study_file = ROOT / "studies" / args.study
    # the study's deviation terms, as a study run stores them for an evaluation
    deviations = {label: float(m.evaluate(res.trajectory, built.reference, built.model))
                  for label, m in zip(built.metric_labels, built.metrics)}
    stored = StoredSolution(study=spec.study.name, eval_id=-1, w=np.asarray(w, dtype=float),
                            anchor_token=built.anchor_token,
                            solution={k: np.asarray(v, dtype=float) for k, v in res.solution.items()},
                            deviations=deviations,
                            study_text=study_file.read_text(encoding="utf-8"),
                            source=" ".join([Path(sys.argv[0]).name, *sys.argv[1:]]))
    print(f"  solution written to {write_solution_file(args.solution, stored)}")


def issue12_figures(model: Any, trajectory: Any, reference: Any, *, running: bool, half_cycle: float,
                    duration_bounds: tuple[float, float] | None) -> tuple[dict[str, Any], list]:
    """``human_figures`` (with ``half_cycle``) and the walking or running criteria of a trajectory.

    Running is compared with Hamner 2013 at 4 m/s (``reference`` is then not used).
    """
    from paretogait.reference import load_reference
    from paretogait.testing import shared_data_or_skip

    if running:
        reference = load_reference(shared_data_or_skip() / "hamner2013" / "tidy_hamner2013_4ms.csv")
    g = human_figures(model, trajectory, reference)
    g["half_cycle"] = float(half_cycle)
    crit = (running_criteria(g, half_cycle=g["half_cycle"], duration_bounds=duration_bounds)
            if running else walking_criteria(g))
    return g, crit


def print_figures(g: dict[str, Any], crit: list, tail: str = "") -> None:
    """The criteria, R^2 and dev of every quantity, the half cycle and the mean pelvis tilt."""
    for what, ok, value in crit:
        print(f"  {'ok  ' if ok else 'FAIL'} {what}: {value}")
    print("  R^2:", ", ".join(f"{q} {v:.2f}" for q, v in g["r2"].items()))
    print("  dev:", ", ".join(f"{q} {v:.2f}" for q, v in g["dev"].items()))
    print(f"  half cycle {g['half_cycle']:.3f} s; pelvis tilt mean {g['pelvis_tilt_mean_deg']:.1f} deg{tail}; "
          f"landing traction |Fx|/Fy {g['traction_early']:.2f}")


def write_figures(out: Path, name: str, g: dict[str, Any], crit: list, trajectory: Any) -> None:
    """``OUT/NAME.json`` (figures and criteria) and ``OUT/NAME.npz`` (the full cycle)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps({**g, "criteria": crit}, indent=1, default=str))
    np.savez(out / f"{name}.npz", percent=trajectory.percent, **trajectory.cycle)


def report(args: argparse.Namespace, spec: Any, built: Any, res: Any) -> dict[str, Any]:
    """Print the issue-12 criteria and figures of a solve; write ``TAG.json`` and ``TAG.npz``."""
    from paretogait.reference import load_reference

    running = "running" in args.study
    if res.F_norm is not None:
        print("  normalised objectives:", ", ".join(f"{v:.3g}" for v in res.F_norm))
    g, crit = issue12_figures(
        built.model, res.trajectory, None if running else load_reference(spec.resolve(spec.reference.path)),
        running=running, half_cycle=float(res.info.get("half_cycle_duration", float("nan"))),
        duration_bounds=built.solver.duration_bounds())
    print_figures(g, crit)
    write_figures(args.out, args.tag, g, crit, res.trajectory)
    return g


def main() -> int:
    args = parser(__doc__.splitlines()[0]).parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        spec, built, w = build_variant(args, Path(tmp))
        w, warm = stored_start(args, w)
        t0 = time.perf_counter()
        res = built.solver.solve(built.problem, w, normalize=True, warm_start=warm)
    print(f"{args.tag}: {res.state} {res.status}, {res.iterations} iterations, "
          f"{time.perf_counter() - t0:.1f} s (under load: not a benchmark)")
    if res.state != "COMPLETE":
        return 1
    if "objective" in res.info:
        print(f"  NLP objective {res.info['objective']:.6g}")
    starts = list(built.solver.starts or [])
    for i, kind in enumerate(starts if "start" in res.info else []):  # a multi-start ([solver] starts)
        print(f"  start {i} ({kind}): {res.info[f'start_{i}_iterations']:.0f} iterations, "
              f"NLP objective {res.info[f'start_{i}_objective']:.6g}" + ("  (kept)" if i == res.info["start"] else ""))
    report(args, spec, built, res)
    save_solution(args, spec, built, w, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
