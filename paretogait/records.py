"""Records that travel between solvers, the study runner and the store.

They hold arrays and plain values only (no plugin objects), so that they
pickle cheaply back from worker processes and map one-to-one onto the HDF5
study schema (``docs/storage.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

__all__ = ["STATES", "Evaluation", "SolveResult", "Trajectory"]

#: Evaluation states, as stored.
STATES = ("COMPLETE", "FAIL")


@dataclass
class Trajectory:
    """A predicted movement.

    ``time`` has shape ``(n,)``; every ``signals[name]`` has shape
    ``(n_channels, n)`` on that time grid (the simulated interval: a half
    cycle for symmetric collocation).  ``distance`` is the distance travelled
    by the pelvis over ``time`` (for per-distance objectives).  ``percent`` and
    ``cycle`` hold the full gait cycle resampled on a percent-of-cycle grid
    (``cycle[name]`` of shape ``(n_channels, len(percent))``), which is what
    deviation metrics compare with reference data.  ``labels[name]`` names the
    channels of a signal.
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    distance: float = float("nan")
    labels: dict[str, tuple[str, ...]] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    percent: np.ndarray | None = None
    cycle: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.time = np.asarray(self.time, dtype=float).ravel()
        n = self.time.size
        clean: dict[str, np.ndarray] = {}
        for name, value in self.signals.items():
            arr = np.asarray(value, dtype=float)
            arr = arr.reshape(1, -1) if arr.ndim == 1 else arr
            if arr.ndim != 2 or arr.shape[1] != n:
                raise ValueError(
                    f"signal {name!r} must have shape (n_channels, {n}); got {arr.shape}"
                )
            clean[name] = arr
        self.signals = clean
        if self.percent is not None:
            self.percent = np.asarray(self.percent, dtype=float).ravel()
            m = self.percent.size
            cyc: dict[str, np.ndarray] = {}
            for name, value in self.cycle.items():
                arr = np.asarray(value, dtype=float)
                arr = arr.reshape(1, -1) if arr.ndim == 1 else arr
                if arr.shape[1] != m:
                    raise ValueError(f"cycle signal {name!r} must have {m} columns; got {arr.shape}")
                cyc[name] = arr
            self.cycle = cyc

    def channel(self, signal: str, label: str, *, cycle: bool = False) -> np.ndarray:
        """One channel of a signal by its label (from the cycle grid when ``cycle``)."""
        source = self.cycle if cycle else self.signals
        if signal not in source:
            raise KeyError(f"no signal {signal!r}; have {sorted(source)}")
        labels = self.labels.get(signal, tuple(str(i) for i in range(source[signal].shape[0])))
        if label not in labels:
            raise KeyError(f"signal {signal!r} has no channel {label!r}; have {list(labels)}")
        return source[signal][labels.index(label)]


@dataclass
class SolveResult:
    """What a lower-level solve returns.

    ``F`` is the raw objective vector ``J`` (one entry per objective),
    ``F_norm`` the normalised ``J~`` (filled in by ``Solver.solve``).
    ``solution`` holds what a warm start needs (e.g. the NLP decision vector
    ``X``), as named 1-D arrays.  ``status``/``message`` are the solver's own
    words (IPOPT's return status, CMA-ES's stop reason...).
    """

    state: Literal["COMPLETE", "FAIL"]
    F: np.ndarray
    status: str = ""
    message: str = ""
    iterations: int = 0
    wall_time: float = 0.0
    F_norm: np.ndarray | None = None
    trajectory: Trajectory | None = None
    solution: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, float] = field(default_factory=dict)

    @staticmethod
    def failed(message: str, *, status: str = "failed", wall_time: float = 0.0,
               iterations: int = 0) -> SolveResult:
        return SolveResult(
            state="FAIL", F=np.array([]), status=status, message=message,
            wall_time=wall_time, iterations=iterations,
        )


@dataclass
class Evaluation:
    """One row of a study's evaluation table (a solve plus its deviations).

    ``role`` is ``"anchor"`` for the single-objective solves that fix the
    normalisation and ``"search"`` for evaluations asked by the search.
    """

    eval_id: int
    w: np.ndarray
    result: SolveResult
    deviations: np.ndarray
    role: str = "search"
    worker: str = ""
    seed: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def state(self) -> str:
        return self.result.state
