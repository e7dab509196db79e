"""Every check of a study that needs no solve, run before its study file is created.

:func:`validate_study` is called by the runner once the plugins are built
(:func:`paretogait.runner.build_study` already checks names, settings with
their declared constraints, NaN/inf, objective signals, solver
capabilities, the search's weights and the normalisation's length) and
before the HDF5 file is created.  It adds the checks that need several
plugins together or the file system:

* each deviation metric against the reference and the model: every
  quantity is in the reference file, has an SD where the metric needs one,
  and is mapped by the model onto one of its signals (a metric's optional
  ``check_reference(reference, model)`` hook);
* the search's plan: the weight vectors it asks for, replayed with a
  constant fitness, within :data:`MAX_EVALUATIONS`;
* where the study file would be written: not a folder, not under a file,
  in a folder that can be written.

It returns a :class:`StudyPlan`, what the study would do; ``paretogait
study check STUDY.toml`` prints it without solving.

Example
-------
>>> from paretogait.config import parse_study
>>> from paretogait.runner import build_study
>>> spec = parse_study('''
... [model]
... name = "toy_point"
... [[objectives]]
... name = "toy_distance"
... anchor = [0.0, 0.0]
... [[objectives]]
... name = "toy_distance"
... anchor = [1.0, 0.0]
... [solver]
... name = "toy_analytic"
... [search]
... name = "lattice"
... divisions = 4
... [executor]
... kind = "serial"
... ''')
>>> plan = validate_study(build_study(spec), out="toy.h5")
>>> plan.n_search, plan.n_anchors, plan.executor
(5, 2, 'serial')
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from paretogait.errors import ConfigError, ParetogaitError, StoreError

if TYPE_CHECKING:
    from paretogait.runner import BuiltStudy

__all__ = ["MAX_EVALUATIONS", "StudyPlan", "check_out_path", "validate_study"]

#: Most search evaluations a study may plan (a larger plan is a typo in the search).
MAX_EVALUATIONS = 100_000
_ROUND = 12  # decimals of a weight vector's identity (as the runner)


@dataclass
class StudyPlan:
    """What a study would do, found without solving."""

    source: str
    name: str
    out: Path
    objective_names: list[str]
    #: Distinct weight vectors the search asks for (replayed with a constant
    #: fitness: exact for searches that do not use the fitness).
    n_search: int
    #: True when the search adapts to the fitness, so ``n_search`` is the count
    #: for a constant fitness only.
    adaptive: bool
    n_anchors: int
    normalization: str
    executor: str
    workers: int
    metric_labels: list[str] = field(default_factory=list)
    reference: str | None = None
    #: ``"new"`` or ``"exists"`` (the runner decides what an existing file means).
    out_state: str = "new"

    def lines(self) -> list[str]:
        """The plan in words, one fact per line."""
        search = (f"{self.n_search} search evaluation{'' if self.n_search == 1 else 's'}"
                  + (" (with a constant fitness; the search adapts to the deviations)"
                     if self.adaptive else ""))
        anchors = (f"{self.n_anchors} anchor solves (normalization kind = 'anchors')"
                   if self.n_anchors else f"no anchor solves (normalization kind = "
                   f"{self.normalization!r})")
        out = [
            f"{self.source}: study {self.name!r} is valid",
            f"objectives ({len(self.objective_names)}): {', '.join(self.objective_names)}",
            search,
            anchors,
            f"executor: {self.executor}, {self.workers} worker(s)",
        ]
        if self.reference is not None:
            out.append(f"reference: {self.reference}; deviations: {', '.join(self.metric_labels)}")
        state = "exists" if self.out_state == "exists" else "would be created"
        out.append(f"study file: {self.out} ({state})")
        return out


def validate_study(built: BuiltStudy, out: str | Path) -> StudyPlan:
    """Run every pre-creation check of a built study; return its plan.

    Raises a :class:`~paretogait.errors.ParetogaitError` whose message starts
    with the study file's path and names the key path and the problem.
    """
    source = built.spec.source
    try:
        _check_metrics(built)
        n_search, adaptive = _count_search(built)
        out_path = check_out_path(out)
    except ParetogaitError as exc:
        msg = str(exc)
        if msg.startswith(f"{source}: "):
            raise
        raise type(exc)(f"{source}: {msg}") from None
    spec = built.spec
    from paretogait.executors import pool_size

    return StudyPlan(
        source=source,
        name=spec.study.name,
        out=out_path,
        objective_names=built.problem.objective_names(),
        n_search=n_search,
        adaptive=adaptive,
        n_anchors=built.n_obj if spec.normalization.kind == "anchors" else 0,
        normalization=spec.normalization.kind,
        executor=spec.executor.kind,
        workers=pool_size(spec.executor),
        metric_labels=list(built.metric_labels),
        reference=str(spec.resolve(spec.reference.path)) if spec.reference else None,
        out_state="exists" if out_path.exists() else "new",
    )


def _check_metrics(built: BuiltStudy) -> None:
    if built.reference is None:
        return
    for i, (metric, label) in enumerate(zip(built.metrics, built.metric_labels)):
        check = getattr(metric, "check_reference", None)
        if check is None:
            continue
        try:
            check(built.reference, built.model)
        except ParetogaitError as exc:
            raise ConfigError(f"reference.metrics[{i}] ({label}): {exc}") from None


def _count_search(built: BuiltStudy) -> tuple[int, bool]:
    """Replay the search with a constant fitness; count the distinct weights it asks."""
    search = copy.deepcopy(built.search)
    n_obj = built.n_obj
    from paretogait.runner import _fit_labels

    search.start(n_obj, built.spec.study.seed,
                 fit_labels=_fit_labels(list(built.metric_labels), built.objectives))
    n_fit = search.n_fit_
    seen: set[tuple[float, ...]] = set()
    while True:
        W = search.ask()
        if len(W) == 0:
            break
        for w in W:
            seen.add(tuple(np.round(np.asarray(w, dtype=float), _ROUND).tolist()))
        if len(seen) > MAX_EVALUATIONS:
            raise ConfigError(
                f"search: the search {built.spec.search.name!r} asks for more than "
                f"{MAX_EVALUATIONS} weight vectors (the limit)"
            )
        search.tell(W, np.zeros((len(W), n_fit)))
    return len(seen), bool(search.needs_fitness)


def check_out_path(out: str | Path) -> Path:
    """Refuse a study-file path that cannot be created: a folder, a path under
    a file, or one in a folder that cannot be written."""
    path = Path(out)
    if path.is_dir():
        raise StoreError(
            f"the study file path {path} is a folder; give a file name such as "
            f"{path / 'study.h5'}"
        )
    if path.exists():
        if not os.access(path, os.R_OK | os.W_OK):
            raise StoreError(f"{path} exists and cannot be read and written")
        return path
    parent = Path(os.path.abspath(path)).parent
    existing: Path = parent
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        raise StoreError(f"cannot create {path}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise StoreError(f"cannot create {path}: the folder {existing} cannot be written")
    return path
