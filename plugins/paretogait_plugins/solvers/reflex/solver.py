"""The ``reflex`` lower-level solver: forward simulation in MuJoCo under seed 001's reflex controller.

For a weight vector ``w`` it runs CMA-ES (:mod:`.optimize`) over the
controller parameters and the initial state, scoring each candidate by
:mod:`.fitness` (fall, target speed, the study's objectives scalarised with
``w``), then re-simulates the best design and returns the same record as
collocation: the trajectory with every model signal, the steady gait cycle
on the percent grid from right heel strike, ``F = J`` of the study's
objectives on that trajectory, CMA-ES generations as ``iterations`` and the
gait figures in ``info``.  The best design itself is returned in
``solution`` (``x``, in the order of ``design_names()``), which is what the
study warm-starts the nearest weights from.

A best design that falls before the end of the simulated time is a ``FAIL``
record (status ``fell:<reason>``) that still carries its design, so that a
study keeps what was found.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field

from paretogait.errors import InputError
from paretogait.interfaces import Problem, Solver
from paretogait.records import SolveResult

__all__ = ["DESIGN_FORMAT", "ReflexSolver", "load_design", "save_design"]

DESIGN_FORMAT = "paretogait-reflex-design"


def design_speed(path: str | os.PathLike) -> float | None:
    """The target speed a design file was made for (its ``speed`` entry), or ``None``."""
    try:
        v = json.loads(Path(path).read_text()).get("speed")
        return float(v) if v is not None else None
    except (OSError, ValueError, TypeError, AttributeError):
        return None


def design_base_state(path: str | os.PathLike, model: Any = None) -> dict[str, np.ndarray] | None:
    """The base initial state a design file was made from (its ``base_state`` entry), or ``None``.

    A design shaped from a gait reference (:mod:`.reference`) offsets that
    reference's heel-strike state instead of the default mid-stride posture;
    its file carries the state so that it is self-contained.  Checked as
    :func:`.reference.parse_base_state` does (sizes too when ``model`` is given).
    """
    from .reference import parse_base_state

    try:
        base = json.loads(Path(path).read_text()).get("base_state")
    except (OSError, ValueError, AttributeError):
        return None
    return None if base is None else parse_base_state(base, f"design file {path}", model)


def load_design(path: str | os.PathLike, names: list[str]) -> np.ndarray:
    """A stored design (JSON written by :func:`save_design`) as a vector in ``names`` order.

    Parameters missing from the file keep their defaults (``nan`` here, to be
    filled by the caller); unknown names in the file are an error.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"reflex: initial design file {p} does not exist")
    try:
        doc = json.loads(p.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"reflex: initial design file {p} is not valid JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != DESIGN_FORMAT or not isinstance(doc.get("values"), dict):
        raise InputError(f"reflex: {p} is not a reflex design file (format {DESIGN_FORMAT!r} with 'values')")
    values = doc["values"]
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise InputError(f"reflex: design file {p} has unknown parameter(s) {unknown[:5]}")
    return np.array([float(values.get(n, math.nan)) for n in names])


def save_design(path: str | os.PathLike, names: list[str], x: np.ndarray, **meta: Any) -> None:
    """Write a design as JSON (name -> value, plus metadata), atomically."""
    write_json(path, {"format": DESIGN_FORMAT, "version": 1, **meta,
                   "values": {n: float(v) for n, v in zip(names, np.asarray(x, dtype=float))}})


def write_json(path: str | os.PathLike, doc: dict[str, Any]) -> None:
    """Write ``doc`` as indented JSON, atomically (a temporary file, then a rename)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    os.replace(tmp, p)


#: Limits of the settings (a typo must not start a simulation of days).
MAX_DURATION = 600.0  # s of simulated time per candidate
MAX_GENERATIONS = 100_000
MAX_POPSIZE = 10_000
MAX_WORKERS = 1024
MAX_RECORD_EVERY = 10_000


def _not_one(popsize: int) -> int:
    if popsize == 1:
        raise ValueError("must be 0 (CMA-ES's default) or >= 2 (CMA-ES needs two candidates)")
    return popsize


class ReflexSolver(Solver):
    """Forward-simulation predictive gait: reflex controller + CMA-ES (seed 001).

    Settings:

    * ``speed`` (m/s, > 0): target forward speed; ``duration`` (s): simulated
      time (seed 001's "as long as possible", here fixed); ``timestep`` (s,
      0.0005-0.005): MuJoCo time step.
    * ``generations``: CMA-ES generations (0: simulate the initial design
      only); ``popsize`` (0: CMA-ES's default 4 + 3 ln n); ``sigma0``: initial
      step as a fraction of every parameter's range; ``workers`` (0: one per
      core) for the population, scored through ``executor`` (``"process"``,
      ``"thread"``, ``"serial"`` or ``"dask"`` with ``address``, a scheduler).
    * ``initial``: a design file (JSON, :func:`save_design`; ``{data}``
      expands to the project's data folder) to start from, or ``""`` for
      the controller's defaults (a design made for another speed keeps its
      initial velocity, :meth:`~.design.ReflexDesign.for_speed`); a warm
      start from the nearest evaluated weights takes precedence, with
      ``sigma0 * warm_sigma_factor``.
    * ``fall_penalty``, ``speed_penalty``, ``effort_weight``, ``effort_cap``,
      ``limit_penalty`` and ``knee_limit`` (rad, knee hyperextension),
      ``grf_penalty`` and ``grf_limit`` (BW, vertical GRF above it),
      ``step_penalty`` and ``min_heel_strikes`` (right heel strikes in the run),
      ``grf_peak_penalty`` and ``grf_peak_limit`` (BW, each contact's peak
      vertical GRF above it), ``knee_flexion_penalty`` and ``min_knee_flexion``
      (rad, each stride's largest knee flexion below it), ``knee_peak_penalty``
      (each stride's largest knee extension above ``knee_limit``),
      ``stride_penalty`` with ``stance_min``/``stance_max`` (stance fraction)
      and ``cycle_min``/``cycle_max`` (s) (each stride outside them),
      ``flight_penalty`` (the fraction of the run with both feet off the
      ground, raw samples: a walk has none), ``robust_perturbation`` (initial-speed perturbation, 0 = off):
      the fitness terms (:mod:`.fitness`); ``min_pelvis_height`` (m) and
      ``max_trunk_angle`` (rad): what counts as a fall.
    * ``stop_at_criterion``: stop CMA-ES as soon as the best design walks the
      whole duration with both half-run speeds within ``speed_tolerance``
      (and at least ``min_heel_strikes`` right heel strikes).
    * ``record_every``: keep every k-th simulation step in the trajectory;
      ``contact_threshold`` (N): foot contact for the controller and the gait
      events.
    * ``checkpoint_dir``: where CMA-ES checkpoints go (``""``: none); a solve
      interrupted mid-way resumes at its last completed generation.
    """

    requires = frozenset({"mujoco"})

    def __init__(
        self,
        *,
        speed: Annotated[float, Field(gt=0)] = 1.3,
        duration: Annotated[float, Field(gt=0, le=MAX_DURATION)] = 10.0,
        timestep: Annotated[float, Field(ge=0.0005, le=0.005)] = 0.002,
        generations: Annotated[int, Field(ge=0, le=MAX_GENERATIONS)] = 100,
        popsize: Annotated[int, Field(ge=0, le=MAX_POPSIZE), AfterValidator(_not_one)] = 0,
        sigma0: Annotated[float, Field(gt=0, le=0.5)] = 0.1,
        workers: Annotated[int, Field(ge=0, le=MAX_WORKERS)] = 0,
        initial: str = "",
        warm_sigma_factor: Annotated[float, Field(gt=0, le=1)] = 0.5,
        fall_penalty: Annotated[float, Field(ge=0)] = 100.0,
        speed_penalty: Annotated[float, Field(ge=0)] = 10.0,
        effort_weight: Annotated[float, Field(ge=0)] = 1.0,
        effort_cap: Annotated[float, Field(ge=0)] = 10.0,
        limit_penalty: Annotated[float, Field(ge=0)] = 0.0,
        knee_limit: float = 0.0,
        grf_penalty: Annotated[float, Field(ge=0)] = 0.0,
        grf_limit: Annotated[float, Field(gt=0)] = 1.4,
        step_penalty: Annotated[float, Field(ge=0)] = 0.0,
        min_heel_strikes: Annotated[int, Field(ge=0, le=10000)] = 0,
        grf_peak_penalty: Annotated[float, Field(ge=0)] = 0.0,
        grf_peak_limit: Annotated[float, Field(gt=0)] = 1.5,
        knee_flexion_penalty: Annotated[float, Field(ge=0)] = 0.0,
        min_knee_flexion: Annotated[float, Field(ge=0, le=math.pi)] = 0.87,
        knee_peak_penalty: Annotated[float, Field(ge=0)] = 0.0,
        stride_penalty: Annotated[float, Field(ge=0)] = 0.0,
        stance_min: Annotated[float, Field(ge=0, le=1)] = 0.5,
        stance_max: Annotated[float, Field(ge=0, le=1)] = 0.8,
        cycle_min: Annotated[float, Field(ge=0)] = 0.8,
        cycle_max: Annotated[float, Field(gt=0)] = 1.6,
        flight_penalty: Annotated[float, Field(ge=0)] = 0.0,
        robust_perturbation: Annotated[float, Field(ge=0, lt=0.5)] = 0.0,
        min_pelvis_height: Annotated[float, Field(ge=0)] = 0.6,
        max_trunk_angle: Annotated[float, Field(gt=0, le=math.pi)] = 1.0,
        stop_at_criterion: bool = False,
        speed_tolerance: Annotated[float, Field(gt=0, lt=1)] = 0.1,
        record_every: Annotated[int, Field(ge=1, le=MAX_RECORD_EVERY)] = 5,
        contact_threshold: Annotated[float, Field(gt=0)] = 20.0,
        checkpoint_dir: str = "",
        executor: Literal["process", "thread", "serial", "dask"] = "process",
        address: str = "",
    ) -> None:
        self.speed = speed
        self.duration = duration
        self.timestep = timestep
        self.generations = generations
        self.popsize = popsize
        self.sigma0 = sigma0
        self.workers = workers
        self.initial = initial
        self.warm_sigma_factor = warm_sigma_factor
        self.fall_penalty = fall_penalty
        self.speed_penalty = speed_penalty
        self.effort_weight = effort_weight
        self.effort_cap = effort_cap
        self.limit_penalty = limit_penalty
        self.knee_limit = knee_limit
        self.grf_penalty = grf_penalty
        self.grf_limit = grf_limit
        self.step_penalty = step_penalty
        self.min_heel_strikes = min_heel_strikes
        self.grf_peak_penalty = grf_peak_penalty
        self.grf_peak_limit = grf_peak_limit
        self.knee_flexion_penalty = knee_flexion_penalty
        self.min_knee_flexion = min_knee_flexion
        self.knee_peak_penalty = knee_peak_penalty
        self.stride_penalty = stride_penalty
        self.stance_min, self.stance_max = stance_min, stance_max
        self.cycle_min, self.cycle_max = cycle_min, cycle_max
        self.flight_penalty = flight_penalty
        self.robust_perturbation = robust_perturbation
        self.min_pelvis_height = min_pelvis_height
        self.max_trunk_angle = max_trunk_angle
        self.stop_at_criterion = stop_at_criterion
        self.speed_tolerance = speed_tolerance
        self.record_every = record_every
        self.contact_threshold = contact_threshold
        self.checkpoint_dir = checkpoint_dir
        self.executor = executor
        self.address = address

    @classmethod
    def example_params(cls) -> dict[str, Any]:
        return {"duration": 0.2, "generations": 1, "popsize": 2, "workers": 1}

    @classmethod
    def check_settings(cls, settings: Mapping[str, Any]) -> None:
        if settings["executor"] == "dask" and not settings["address"]:
            raise ValueError("address: must be the Dask scheduler address (tcp://host:8786) "
                             "when executor = 'dask'")

    # ------------------------------------------------------------ pieces
    def fitness_settings(self) -> Any:
        from .fitness import FitnessSettings

        return FitnessSettings(
            speed=float(self.speed), duration=float(self.duration), timestep=float(self.timestep),
            fall_penalty=float(self.fall_penalty), speed_penalty=float(self.speed_penalty),
            effort_weight=float(self.effort_weight), effort_cap=float(self.effort_cap),
            limit_penalty=float(self.limit_penalty), knee_limit=float(self.knee_limit),
            grf_penalty=float(self.grf_penalty), grf_limit=float(self.grf_limit),
            step_penalty=float(self.step_penalty), min_heel_strikes=int(self.min_heel_strikes),
            grf_peak_penalty=float(self.grf_peak_penalty), grf_peak_limit=float(self.grf_peak_limit),
            knee_flexion_penalty=float(self.knee_flexion_penalty), min_knee_flexion=float(self.min_knee_flexion),
            knee_peak_penalty=float(self.knee_peak_penalty), stride_penalty=float(self.stride_penalty),
            stance_min=float(self.stance_min), stance_max=float(self.stance_max),
            cycle_min=float(self.cycle_min), cycle_max=float(self.cycle_max),
            flight_penalty=float(self.flight_penalty), robust_perturbation=float(self.robust_perturbation),
            min_pelvis_height=float(self.min_pelvis_height), max_trunk_angle=float(self.max_trunk_angle),
            record_every=int(self.record_every), contact_threshold=float(self.contact_threshold),
            base_state=self._base_state(),
        )

    def _base_state(self) -> dict[str, np.ndarray] | None:
        from paretogait.config import expand_path

        return design_base_state(expand_path(self.initial, Path.cwd())) if self.initial else None

    def design(self, model: Any) -> Any:
        from .design import ReflexDesign

        return ReflexDesign(model, timestep=float(self.timestep),
                            controller_options={"contact_threshold": float(self.contact_threshold)})

    def design_names(self, model: Any) -> list[str]:
        return self.design(model).names

    def initial_design(self, model: Any) -> np.ndarray:
        from paretogait.config import expand_path

        design = self.design(model)
        x = design.space.default
        if self.initial:
            path = expand_path(self.initial, Path.cwd())
            stored = load_design(path, design.names)
            x = np.where(np.isnan(stored), x, stored)
            made_for = design_speed(path)
            if made_for is not None:
                x = design.for_speed(x, made_for, float(self.speed))
        return design.space.check(x)

    def check_model(self, model: Any) -> None:
        from paretogait.config import expand_path

        from .parameters import UncoveredMuscleError

        super().check_model(model)
        try:  # compiled once per model (or read from the cache): a missing C compiler is found here
            model.forward_step()
        except RuntimeError as exc:
            raise InputError(f"reflex: the model's compiled forward step cannot be built: {exc}") from None
        try:
            self.design(model)  # a muscle the law table does not cover is an error here
        except UncoveredMuscleError as exc:
            raise InputError(f"reflex: {exc}") from None
        if self.initial:
            self.initial_design(model)  # a missing or bad design file is an error when the study is built
            design_base_state(expand_path(self.initial, Path.cwd()), model)  # its base state fits the model

    # ------------------------------------------------------------ solve
    def _solve(self, problem: Problem, w: np.ndarray, *, warm_start: SolveResult | None,
               seed: int, normalize: bool) -> SolveResult:
        from .fitness import Evaluator
        from .optimize import optimize, walking_criterion

        settings = self.fitness_settings()
        if not normalize:  # anchors: raw objectives
            from dataclasses import replace

            from paretogait.interfaces import Normalization

            problem = replace(problem, normalization=Normalization.identity(problem.n_obj))
        design = self.design(problem.model)
        x0 = self.initial_design(problem.model)
        sigma0 = float(self.sigma0)
        warm_x = (warm_start.solution or {}).get("x") if warm_start is not None else None
        if warm_x is not None and np.asarray(warm_x).size == len(design):
            x0 = np.clip(np.asarray(warm_x, dtype=float), design.space.lower, design.space.upper)
            sigma0 *= float(self.warm_sigma_factor)
        checkpoint = None
        if self.checkpoint_dir:
            d = Path(self.checkpoint_dir)
            d.mkdir(parents=True, exist_ok=True)
            tag = "-".join(f"{v:.6f}" for v in w)
            checkpoint = d / f"reflex-{problem.token[:12] or 'problem'}-{tag}-seed{seed}.pkl"
        speed = float(self.speed)
        stop = (lambda s: walking_criterion(s, speed, float(self.speed_tolerance),
                                                     int(self.min_heel_strikes))) if self.stop_at_criterion else None
        workers = int(self.workers) or (os.cpu_count() or 1)
        opt = optimize(problem, w, settings, x0=x0, sigma0=sigma0, popsize=int(self.popsize) or None,
                       max_generations=int(self.generations), seed=int(seed), workers=workers,
                       checkpoint=checkpoint, stop_when=stop, executor=str(self.executor),
                       address=str(self.address),
                       controller_options={"contact_threshold": float(self.contact_threshold)})
        ev = Evaluator(problem, settings, design)
        res = ev.simulate(opt.x)
        solution = {"x": opt.x.copy()}
        # for the report (paretogait.report): CMA-ES fitness per generation and the
        # controller's state per limb (columns r, l) on the trajectory's record grid
        for key in ("best_fitness", "generation_best", "median"):
            solution[f"cma_{key}"] = np.array([row[key] for row in opt.history], dtype=float)
        k = max(int(self.record_every), 1)
        if len(res.time):
            solution["fsm_time"] = np.asarray(res.time[::k], dtype=float)
            solution["fsm_state_r"] = np.asarray(res.fsm_state[::k, 0], dtype=float)
            solution["fsm_state_l"] = np.asarray(res.fsm_state[::k, 1], dtype=float)
        info: dict[str, float] = {"fitness": float(opt.score.fitness), "generations": float(opt.generations),
                                  "evaluations": float(opt.evaluations), "time_reached": float(res.time_reached),
                                  "speed_first_half": float(opt.score.speed_first),
                                  "speed_second_half": float(opt.score.speed_second)}
        if res.status != "completed" or len(res.time) < 2:
            out = SolveResult.failed(f"best design stops at {res.time_reached:.3f} s: {res.status} {res.message}".strip(),
                                     status=f"fell:{res.status}", iterations=opt.generations)
            out.solution, out.info = solution, info
            return out
        J, traj, figures = ev.objectives(res, all_signals=True)
        info.update(figures)
        return SolveResult(state="COMPLETE", F=J, status=f"cma:{opt.stop}", iterations=opt.generations,
                           trajectory=traj, solution=solution, info=info)
