"""The ``pattern_search`` search: generalised pattern search (GPS) on the weight simplex.

Seed 000 solves its upper level (equation 3: minimise ``dev(w)`` subject to
``0 <= w <= 1`` and ``sum(w) = 1``) with MATLAB's ``patternsearch``.  This is
the same algorithm, written for the simplex:

* **Poll directions** ``d = e_i - e_j`` for every ordered pair ``i != j``
  (``n (n - 1)`` directions): every direction keeps ``sum(w) = 1``, and they
  positively span the simplex's tangent space, which is what GPS needs.
* **Poll** (complete poll, MATLAB's ``UseCompletePoll = true``): every point
  ``x + t d`` with ``t = min(mesh, x_j)`` (the step is shortened at a bound so
  that no weight becomes negative; a direction with ``x_j = 0`` is skipped) is
  asked **as one batch**, so the study's workers solve the poll in parallel.
  The first batch holds the start point as well.
* **Success**: the best poll point improves on the incumbent by more than
  ``min_decrease`` (default 0: simple decrease, as MATLAB's): it becomes the
  incumbent and the mesh grows by ``expansion`` (at most ``max_mesh``).
  **Failure**: the mesh shrinks by ``contraction``.  A ``min_decrease > 0``
  (a sufficient-decrease rule) keeps a deviation that is flat in some
  directions, up to the lower level's solver noise, from counting those
  noise-sized gains as successes and growing the mesh on them.
* **Search step** (optional, ``search_lattice = k``): before the first poll
  the whole Das-Dennis lattice with ``k`` divisions (the ``lattice`` search's
  points) is asked as one batch with the start point, and the poll starts
  from the best of them.  This is GPS's search step (MATLAB's
  ``SearchFcn``, e.g. ``searchlhs``, a Latin-hypercube search in the first
  iteration): a global look over the simplex that makes the local poll's
  result depend less on its start.  The lattice points count against the
  budget.
* **Stop** (``stop_reason_``): ``"mesh_size"`` when the mesh falls below
  ``mesh_tol``; ``"function_tol"`` when a successful poll improves the
  incumbent by less than ``function_tol``; ``"budget"`` when
  ``max_evaluations`` weight vectors have been asked (the last poll is cut to
  the budget); ``"no_directions"`` when no poll point is left (``n = 1``).

Points already evaluated (an incumbent's neighbours are often polled again
after a contraction) are answered from the search's memory and neither
asked again nor counted against the budget; the study runner also never
solves a weight vector twice.  The search draws no random numbers: given
the told values it is fully deterministic (``seed`` is unused).

Example::

    [search]
    name = "pattern_search"
    initial_weights = [0.25, 0.25, 0.25, 0.25]   # w_g of seed 000
    initial_mesh = 0.125
    max_evaluations = 60
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from paretogait.errors import InputError
from paretogait.interfaces import Search, check_weights

__all__ = ["PatternSearch"]

_DIGITS = 12


def _key(w: np.ndarray) -> tuple[float, ...]:
    return tuple(np.round(np.asarray(w, dtype=float), _DIGITS).tolist())


class PatternSearch(Search):
    """Generalised pattern search on the simplex (see the module docstring).

    Parameters
    ----------
    initial_weights:
        The start point ``w_g``; empty for equal weights ``1/n``.  Must be on
        the simplex.
    initial_mesh:
        First step length along ``e_i - e_j`` (default 0.125: from equal
        weights 0.25, a step moves 0.125 from one weight to another).
    expansion, contraction:
        Mesh factors on success (default 2) and failure (default 0.5),
        MATLAB's defaults.
    max_mesh:
        Upper bound of the mesh (default 0.5).
    mesh_tol:
        Stop when the mesh falls below this (default 0.01: weights are
        resolved to about 1 %).
    function_tol:
        Stop when a successful poll improves the fitness by less than this
        (default 1e-3, absolute, in deviation units).
    min_decrease:
        A poll succeeds only when it improves by more than this (default 0).
    max_evaluations:
        The budget: at most this many weight vectors are asked (default 100).
    search_lattice:
        Divisions of the Das-Dennis lattice asked as the search step before
        the first poll (default 0: no search step; 8 on four objectives is
        165 points).
    """

    needs_fitness = True

    def __init__(self, *, initial_weights: list[float] | None = None,
                 initial_mesh: Annotated[float, Field(gt=0)] = 0.125,
                 expansion: Annotated[float, Field(ge=1)] = 2.0,
                 contraction: Annotated[float, Field(gt=0, lt=1)] = 0.5,
                 max_mesh: Annotated[float, Field(gt=0)] = 0.5,
                 mesh_tol: Annotated[float, Field(gt=0)] = 0.01,
                 function_tol: Annotated[float, Field(ge=0)] = 1e-3,
                 min_decrease: Annotated[float, Field(ge=0)] = 0.0,
                 max_evaluations: Annotated[int, Field(ge=1)] = 100,
                 search_lattice: Annotated[int, Field(ge=0, le=50)] = 0) -> None:
        self.initial_weights = initial_weights
        self.initial_mesh = initial_mesh
        self.expansion = expansion
        self.contraction = contraction
        self.max_mesh = max_mesh
        self.mesh_tol = mesh_tol
        self.function_tol = function_tol
        self.min_decrease = min_decrease
        self.max_evaluations = max_evaluations
        self.search_lattice = search_lattice

    @classmethod
    def example_params(cls) -> dict[str, object]:
        return {"max_evaluations": 40, "initial_mesh": 0.25}

    def _check_settings(self) -> None:
        # each setting's own range is declared in the signature (checked with the study file);
        # what relates two settings is checked here
        if self.initial_mesh > self.max_mesh:
            raise InputError(
                f"search.initial_mesh ({self.initial_mesh}) must be <= max_mesh ({self.max_mesh})"
            )

    def _search_points(self, n_obj: int) -> list[np.ndarray]:
        """The search step's lattice (empty without one)."""
        if not self.search_lattice:
            return []
        from paretogait_plugins.searches.lattice import das_dennis

        return list(das_dennis(n_obj, int(self.search_lattice)))

    def _start(self, n_obj: int, seed: int) -> None:
        self._check_settings()
        search = self._search_points(n_obj)
        if len(search) + 1 > self.max_evaluations:
            raise InputError(f"search.search_lattice = {self.search_lattice} asks {len(search)} weight vectors on "
                             f"{n_obj} objectives, more than max_evaluations ({self.max_evaluations}) leaves")
        if self.initial_weights is None or len(self.initial_weights) == 0:
            x0 = np.full(n_obj, 1.0 / n_obj)
        else:
            x0 = check_weights(self.initial_weights, n_obj,
                               what="search.initial_weights (the start point w_g)")
        self.x_ = x0 / x0.sum()
        self.f_: float | None = None
        self.mesh_ = float(self.initial_mesh)
        self.known_: dict[tuple[float, ...], float] = {}
        self.asked_count_ = 0
        self.poll_: list[np.ndarray] = []
        self.search_ = search
        self.n_iter_ = 0
        self.directions_ = [
            (i, j) for i in range(n_obj) for j in range(n_obj) if i != j
        ]

    @property
    def budget_(self) -> int:
        return int(self.max_evaluations)

    def _poll_points(self) -> list[np.ndarray]:
        pts: list[np.ndarray] = []
        seen = {_key(self.x_)}
        for i, j in self.directions_:
            t = min(self.mesh_, float(self.x_[j]))
            if t <= 1e-12:
                continue
            p = self.x_.copy()
            p[i] += t
            p[j] -= t
            p = np.clip(p, 0.0, 1.0)
            p /= p.sum()
            k = _key(p)
            if k not in seen:
                seen.add(k)
                pts.append(p)
        return pts

    def _ask(self) -> np.ndarray:
        while True:
            if self.stop_reason_:
                return np.zeros((0, self.n_obj_))
            if self.f_ is None:
                if self.search_:  # the search step: the start and the lattice, each point once
                    start = _key(self.x_)
                    step = list({_key(p): p for p in self.search_ if _key(p) != start}.values())
                    candidates = [self.x_, *step]
                else:
                    candidates = [self.x_, *self._poll_points()]
            else:
                if self.mesh_ < self.mesh_tol:
                    self.stop_reason_ = "mesh_size"
                    continue
                candidates = self._poll_points()
                if not candidates:
                    self.stop_reason_ = "no_directions"
                    continue
            self.poll_ = candidates
            new = [p for p in candidates if _key(p) not in self.known_]
            room = self.max_evaluations - self.asked_count_
            if new and room <= 0:
                self.stop_reason_ = "budget"
                continue
            if len(new) > room:
                new = new[:room]
                self.poll_ = [p for p in candidates if _key(p) in self.known_] + new
            if new:
                self.asked_count_ += len(new)
                return np.array(new)
            # the whole poll is known: decide without asking
            self._update()

    def _tell(self, W: np.ndarray, fitness: np.ndarray, failed: np.ndarray) -> None:
        for w, f in zip(W, fitness[:, 0]):
            self.known_[_key(w)] = float(f)
        self._update()
        if not self.stop_reason_ and self.asked_count_ >= self.max_evaluations:
            self.stop_reason_ = "budget"

    def _update(self) -> None:
        """One GPS iteration on the poll just answered: move or contract."""
        self.n_iter_ += 1
        values = [(self.known_[_key(p)], k) for k, p in enumerate(self.poll_)
                  if _key(p) in self.known_]
        if self.f_ is None and self.search_:
            # the search step: the poll starts from its best point (the mesh unchanged)
            f_best, k_best = min(values)
            self.x_, self.f_ = self.poll_[k_best].copy(), f_best
            return
        if self.f_ is None:
            self.f_ = self.known_[_key(self.x_)]
            values = [v for v in values if _key(self.poll_[v[1]]) != _key(self.x_)]
        if not values:
            self.mesh_ *= self.contraction
            return
        f_best, k_best = min(values)
        if f_best < self.f_ - self.min_decrease:
            gain = self.f_ - f_best
            self.x_ = self.poll_[k_best].copy()
            self.f_ = f_best
            self.mesh_ = min(self.mesh_ * self.expansion, self.max_mesh)
            if gain < self.function_tol:
                self.stop_reason_ = "function_tol"
        else:
            self.mesh_ *= self.contraction
