"""Named, bounded design vector of the reflex controller.

A :class:`DesignSpace` is an ordered registry of :class:`ParameterSpec`
(name, lower, upper, default, description).  The controller builds its space
from the law table (:mod:`.controller`); a CMA-ES layer optimises the vector
``x`` in that order (``space.names``), and :meth:`DesignSpace.check` rejects a
value outside its bounds with an error naming the parameter.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["DesignSpace", "ParameterBoundsError", "ParameterSpec", "UncoveredMuscleError"]


class ParameterBoundsError(ValueError):
    """A controller parameter is outside its bounds (the message names it)."""


class UncoveredMuscleError(ValueError):
    """The model has a muscle that the controller's law table does not cover."""


@dataclass(frozen=True)
class ParameterSpec:
    name: str
    lower: float
    upper: float
    default: float
    description: str = ""

    def __post_init__(self) -> None:
        if not (self.lower <= self.default <= self.upper):
            raise ValueError(f"parameter {self.name!r}: default {self.default} not in [{self.lower}, {self.upper}]")


class DesignSpace:
    """Ordered registry of named, bounded parameters."""

    def __init__(self, specs: Iterable[ParameterSpec]) -> None:
        self.specs: list[ParameterSpec] = []
        self.index: dict[str, int] = {}
        for s in specs:
            self.add(s)

    def add(self, spec: ParameterSpec) -> int:
        if spec.name in self.index:
            old = self.specs[self.index[spec.name]]
            if (old.lower, old.upper, old.default) != (spec.lower, spec.upper, spec.default):
                raise ValueError(f"parameter {spec.name!r} registered twice with different bounds/defaults")
            return self.index[spec.name]
        self.index[spec.name] = len(self.specs)
        self.specs.append(spec)
        return self.index[spec.name]

    def __len__(self) -> int:
        return len(self.specs)

    def __contains__(self, name: str) -> bool:
        return name in self.index

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.specs]

    @property
    def lower(self) -> np.ndarray:
        return np.array([s.lower for s in self.specs])

    @property
    def upper(self) -> np.ndarray:
        return np.array([s.upper for s in self.specs])

    @property
    def default(self) -> np.ndarray:
        return np.array([s.default for s in self.specs])

    def check(self, x: np.ndarray) -> np.ndarray:
        """``x`` as a float array; raises :class:`ParameterBoundsError` naming the first offending parameter."""
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.shape != (len(self),):
            raise ParameterBoundsError(f"design vector has {x.size} entries, expected {len(self)}")
        lo, hi = self.lower, self.upper
        bad = np.flatnonzero(~((x >= lo) & (x <= hi)))  # NaN is out of bounds too
        if bad.size:
            msgs = [f"{self.specs[i].name}={x[i]!r} not in [{lo[i]}, {hi[i]}]" for i in bad[:5]]
            more = f" (and {bad.size - 5} more)" if bad.size > 5 else ""
            raise ParameterBoundsError("controller parameter out of bounds: " + "; ".join(msgs) + more)
        return x

    def vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Defaults overridden by ``values`` (name -> value); unknown names raise ``KeyError``."""
        x = self.default
        for k, v in (values or {}).items():
            if k not in self.index:
                raise KeyError(f"unknown controller parameter {k!r}")
            x[self.index[k]] = float(v)
        return x

    def as_dict(self, x: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(self.names, np.asarray(x, dtype=float))}
