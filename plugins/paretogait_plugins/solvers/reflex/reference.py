"""A gait reference for shaping a reflex design: start state and joint-angle cycle of a prediction.

A reflex controller found by CMA-ES from its defaults settles in whatever
basin its first survivors fall into (docs/forward_simulation.md: stiff-legged
gaits locked near 2.4-3.0 m/s).  A *gait reference* made from the project's
own collocation prediction of the same task (not from experimental data,
which the upper level compares against) gives CMA-ES a start and a shape:

* ``base_state``: the predicted state at right heel strike (``q``, ``qdot``
  and muscle activations ``a`` in the model's order), which replaces the
  design's default mid-stride posture (:meth:`.design.ReflexDesign.initial_state`
  adds the ``init.*`` offsets to it);
* ``cycle``: the predicted joint angles over one full gait cycle, 0-100 %
  from right heel strike at 101 points (a symmetric half cycle followed by
  its mirror), for the fitness's optional tracking term
  (:class:`.fitness.FitnessSettings` ``track_weight``).

Files: JSON, ``{"format": "paretogait-gait-reference", "version": 1,
"coordinates": [...], "base_state": {...}, "cycle": {coordinate: [101]},
"speed", "cycle_duration", provenance...}``, written by
``paretogait reflex reference STUDY --out FILE``.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from paretogait.errors import InputError, ParetogaitError

__all__ = [
    "REFERENCE_FORMAT",
    "load_reference",
    "parse_base_state",
    "reference_from_trajectory",
    "save_reference",
    "tracked",
]

REFERENCE_FORMAT = "paretogait-gait-reference"


def tracked(model: Any) -> tuple[str, ...]:
    """Joint angles the tracking term compares (rad): :func:`.design.tracked_coordinates` of the layout."""
    from .design import tracked_coordinates

    return tracked_coordinates(model.layout())


def reference_from_trajectory(model: Any, traj: Any, *, half_cycle: bool = True) -> dict[str, Any]:
    """The reference of a collocation trajectory that starts at right heel strike.

    ``half_cycle``: the trajectory is a symmetric half cycle (the collocation
    studies' default), completed by its mirror; otherwise a full cycle.
    """
    lay = model.layout()
    coords = lay.coordinate_names
    muscles = list(lay.muscles)
    i_tx = lay.index(lay.base.forward)
    t = np.asarray(traj.time, dtype=float)
    q = np.asarray(traj.signals["q"], dtype=float)
    qd = np.asarray(traj.signals["qdot"], dtype=float)
    a = np.asarray(traj.signals["a"], dtype=float)
    if q.shape[0] != len(coords) or q.shape[1] != t.size or t.size < 3:
        raise ValueError(f"trajectory q has shape {q.shape}, expected ({len(coords)}, {t.size})")
    T = float(t[-1] - t[0])
    if half_cycle:
        q2 = np.asarray(model.mirror.apply("q", q), dtype=float)
        q2[i_tx] += q[i_tx, -1] - q[i_tx, 0]
        tt = np.r_[t - t[0], (t - t[0])[1:] + T]
        qq = np.hstack([q, q2[:, 1:]])
        duration = 2.0 * T
    else:
        tt, qq, duration = t - t[0], q, T
    pct = np.linspace(0.0, 1.0, 101) * duration
    cycle = {c: np.interp(pct, tt, qq[coords.index(c)]).tolist() for c in tracked(model)}
    distance = float(qq[i_tx, -1] - qq[i_tx, 0])
    return {
        "format": REFERENCE_FORMAT,
        "version": 1,
        "coordinates": coords,
        "muscles": muscles,
        "base_state": {"q": q[:, 0].tolist(), "qdot": qd[:, 0].tolist(), "a": a[:, 0].tolist()},
        "cycle": cycle,
        "cycle_duration": duration,
        "speed": distance / duration,
    }


def save_reference(path: str | os.PathLike, ref: dict[str, Any], **meta: Any) -> None:
    """Write a reference (and provenance ``meta``) as JSON, atomically."""
    from .solver import write_json

    write_json(path, {**ref, **meta})


def parse_base_state(raw: Any, source: str, model: Any = None) -> dict[str, np.ndarray]:
    """``{"q", "qdot", "a"}`` as float vectors, finite (and of the model's sizes when ``model`` is given).

    ``source`` names the file in the one-line :class:`InputError`.
    """
    try:
        state = {k: np.asarray(raw[k], dtype=float) for k in ("q", "qdot", "a")}
    except (KeyError, TypeError, ValueError):
        raise InputError(f"reflex: {source} has a bad 'base_state' (needs q, qdot, a)") from None
    if not all(v.ndim == 1 and np.all(np.isfinite(v)) for v in state.values()):
        raise InputError(f"reflex: {source} has a bad 'base_state' (non-finite or not vectors)")
    if model is not None:
        nq, nm = model.layout().nq, model.layout().nm
        if state["q"].size != nq or state["qdot"].size != nq or state["a"].size != nm:
            raise InputError(f"reflex: the 'base_state' of {source} does not fit the model "
                             f"({nq} coordinates, {nm} muscles)")
    return state


def load_reference(path: str | os.PathLike, model: Any) -> dict[str, Any]:
    """A reference file checked against ``model`` (coordinates, muscles); one-line errors."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"reflex: gait reference file {p} does not exist")
    try:
        doc = json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"reflex: gait reference file {p} is not valid JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != REFERENCE_FORMAT:
        raise InputError(f"reflex: {p} is not a gait reference file (format {REFERENCE_FORMAT!r})")
    coords = model.layout().coordinate_names
    muscles = list(model.layout().muscles)
    if doc.get("coordinates") != coords or doc.get("muscles") != muscles:
        raise InputError(f"reflex: gait reference {p} was made for another model (coordinates/muscles differ)")
    state = parse_base_state(doc.get("base_state") or {}, f"gait reference {p}", model)
    try:
        cycle = {c: np.asarray(doc["cycle"][c], dtype=float) for c in tracked(model)}
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"reflex: gait reference {p} lacks or has a bad entry ({exc})") from None
    if any(v.shape != (101,) or not np.all(np.isfinite(v)) for v in cycle.values()):
        raise InputError(f"reflex: gait reference {p} has a cycle of the wrong size or non-finite values")
    return {**doc, "base_state": state, "cycle": cycle}


def main(argv: list[str] | None = None) -> int:
    """``python -m paretogait_plugins.solvers.reflex.reference ARGS``: the same as ``paretogait reflex reference ARGS``."""
    from .cli import invoke

    return invoke(["reference", *(sys.argv[1:] if argv is None else argv)])


def run(args: Any, argv: list[str]) -> int:
    """Solve a collocation study's first weight vector and write its gait reference (``args``: the
    options of ``paretogait reflex reference`` by name); returns the exit code."""
    import platform
    import shlex

    from paretogait.config import NormalizationSection, load_study_file
    from paretogait.runner import build_study

    try:
        spec = load_study_file(args.study)
        if (args.utopia is None) != (args.nadir is None):
            raise InputError("--utopia and --nadir go together")
        if args.utopia is not None:
            spec = spec.model_copy(update={"normalization": NormalizationSection(
                kind="fixed", utopia=list(args.utopia), nadir=list(args.nadir))})
        built = build_study(spec)
        built.search.start(built.n_obj, spec.study.seed)
        w = np.asarray(built.search.ask()[0], dtype=float)
        res = built.solver.solve(built.problem, w, normalize=True)
        if res.state != "COMPLETE" or res.trajectory is None:
            raise InputError(f"the collocation solve did not complete: {res.state} {res.message}")
        ref = reference_from_trajectory(built.model, res.trajectory)
    except ParetogaitError as exc:  # a bad study file, plugin or input: one line, exit 2
        print(f"error: {exc}", file=sys.stderr)
        return 2
    save_reference(
        args.out, ref, study=str(args.study), weights=w.tolist(), solver_message=str(res.message),
        command="paretogait reflex reference " + " ".join(shlex.quote(a) for a in argv),
        machine=f"{platform.machine()} {os.cpu_count()} cores, Python {platform.python_version()}",
    )
    print(f"wrote {args.out}: {ref['speed']:.3f} m/s, cycle {ref['cycle_duration']:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
