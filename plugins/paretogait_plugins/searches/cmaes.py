"""The ``cmaes`` search: CMA-ES (the ``cma`` package) over the weight simplex.

CMA-ES searches an unconstrained vector ``z`` in ``R^n`` (``n`` objectives);
the weights it asks are its **softmax**::

    w_i = exp(z_i) / sum_k exp(z_k)

a smooth map onto the open simplex (every ``w_i > 0``, ``sum(w) = 1``), so
no asked ``w`` is ever off the simplex and no repair is needed.  Adding a
constant to every ``z_i`` leaves ``w`` unchanged; CMA-ES is indifferent to
that flat direction (it only rescales nothing along it).  A weight can come
arbitrarily close to 0 but never reach it; for seed 000's problem that is
no loss (``w = e_i`` are the anchors, solved by the normalisation anyway).
The search starts at ``z0 = log(w0)`` (``w0 = initial_weights``, equal
weights when empty; entries must be > 0) with step size ``sigma0`` in logit
units (``sigma0 = 0.5`` moves a weight by a factor of about 1.6).

Each generation's ``popsize`` candidates are asked as one batch.  With
``ask_start = true`` the first batch holds the start point ``w0`` as well
(ahead of the first generation; it is evaluated and counted against the
budget, but not told to ``cma``): a study with ``[study] warm_start =
"start"`` then starts every solve from the solution at ``w0``, the same start
point as ``pattern_search``'s.  ``logit_bound = b`` keeps every logit in
``[-b, b]`` (``cma``'s own ``bounds`` handling), so no weight falls below
``exp(-2 b)`` times another: without it a generation that happens to be
told good values far out can walk the logits off towards a vertex where the
deviation is flat.  Stop
reasons (``stop_reason_``): ``"budget"`` (the next generation would exceed
``max_evaluations``), and the ``cma`` criteria ``"tolfun"`` (the range of
recent best fitness values below ``tol_fun``), ``"tolx"`` (every step below
``tol_x``, in ``z``), or any other ``cma`` stop key (``"tolstagnation"``...).

Deterministic given ``seed``: ``cma`` draws from NumPy's global random
state, so the search keeps its own copy of that state and swaps it in
around every call into ``cma`` (nothing else in the process can perturb the
replay of a resumed study).

Example::

    [search]
    name = "cmaes"
    popsize = 6
    sigma0 = 0.5
    max_evaluations = 60
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import Field

from paretogait.errors import InputError
from paretogait.interfaces import Search, check_weights

from ._random import GlobalRandomStream

__all__ = ["CmaEs", "softmax"]


def softmax(z: np.ndarray) -> np.ndarray:
    """Rows of ``z`` mapped onto the simplex (numerically safe)."""
    z = np.atleast_2d(np.asarray(z, dtype=float))
    e = np.exp(z - z.max(axis=1, keepdims=True))
    return e / e.sum(axis=1, keepdims=True)


class CmaEs(Search):
    """CMA-ES over softmax logits of the weights (see the module docstring).

    Parameters
    ----------
    initial_weights:
        Start weights ``w0`` (every entry > 0); empty for equal weights.
    ask_start:
        Ask ``w0`` itself in the first batch (default false).
    logit_bound:
        Bound ``b`` of every logit, ``-b <= z_i <= b`` (default: none).
    sigma0:
        Initial step size in logit units (default 0.5).
    popsize:
        Candidates per generation (default 6, at least 2); one batch each.
    max_evaluations:
        The budget: at most this many weight vectors are asked (default 120).
    tol_fun:
        ``cma``'s ``tolfun`` (default 1e-3, in deviation units).
    tol_x:
        ``cma``'s ``tolx`` (default 1e-3, in logit units).
    """

    needs_fitness = True

    def __init__(self, *, initial_weights: list[float] | None = None,
                 sigma0: Annotated[float, Field(gt=0)] = 0.5,
                 popsize: Annotated[int, Field(ge=2)] = 6,
                 max_evaluations: Annotated[int, Field(ge=1)] = 120,
                 tol_fun: Annotated[float, Field(ge=0)] = 1e-3,
                 tol_x: Annotated[float, Field(ge=0)] = 1e-3,
                 ask_start: bool = False,
                 logit_bound: Annotated[float, Field(gt=0)] | None = None) -> None:
        self.initial_weights = initial_weights
        self.ask_start = ask_start
        self.logit_bound = logit_bound
        self.sigma0 = sigma0
        self.popsize = popsize
        self.max_evaluations = max_evaluations
        self.tol_fun = tol_fun
        self.tol_x = tol_x

    @classmethod
    def example_params(cls) -> dict[str, Any]:
        return {"popsize": 4, "max_evaluations": 40, "ask_start": True, "logit_bound": 2.0}

    @property
    def budget_(self) -> int:
        return int(self.max_evaluations)

    def _start(self, n_obj: int, seed: int) -> None:
        import cma

        if n_obj < 2:
            raise InputError("search 'cmaes' needs at least two objectives to weigh")
        if self.initial_weights is None or len(self.initial_weights) == 0:
            w0 = np.full(n_obj, 1.0 / n_obj)
        else:
            w0 = check_weights(self.initial_weights, n_obj,
                               what="search.initial_weights (the start point)")
            if np.any(w0 <= 0):
                raise InputError(
                    f"search.initial_weights must all be > 0 for cmaes (the softmax map never "
                    f"reaches 0); got {w0.tolist()}"
                )
        z0 = np.log(w0)
        z0 -= z0.mean()
        bounds = [None, None]
        if self.logit_bound is not None:
            b = float(self.logit_bound)
            if np.any(np.abs(z0) > b):
                raise InputError(
                    f"search.initial_weights {w0.tolist()} lie outside logit_bound = {b} "
                    f"(centred logits {np.round(z0, 3).tolist()})"
                )
            bounds = [-b, b]
        self.w0_ = softmax(z0)[0]
        self.rng_ = GlobalRandomStream()
        with self.rng_.active():
            self.es_ = cma.CMAEvolutionStrategy(z0, float(self.sigma0), {
                "popsize": int(self.popsize),
                "bounds": bounds,
                "seed": int(seed) + 1,  # cma treats seed 0 as "from the clock"
                "verbose": -9,
                "tolfun": float(self.tol_fun),
                "tolx": float(self.tol_x),
                "maxfevals": int(self.max_evaluations),
                "CMA_diagonal": False,
            })
        self.Z_: np.ndarray | None = None
        self.asked_count_ = 0
        self.start_pending_ = bool(self.ask_start)
        self.with_start_ = False

    def _ask(self) -> np.ndarray:
        if self.stop_reason_:
            return np.zeros((0, self.n_obj_))
        extra = 1 if self.start_pending_ else 0
        if self.asked_count_ + self.popsize + extra > self.max_evaluations:
            self.stop_reason_ = "budget"
            return np.zeros((0, self.n_obj_))
        stop = {k: v for k, v in self.es_.stop().items() if k != "maxfevals"}
        if stop:
            self.stop_reason_ = min(stop)
            return np.zeros((0, self.n_obj_))
        with self.rng_.active():
            Z = np.array(self.es_.ask())
        self.Z_ = Z
        W = softmax(Z)
        self.with_start_ = self.start_pending_
        if self.start_pending_:
            self.start_pending_ = False
            W = np.vstack([self.w0_, W])
        self.asked_count_ += len(W)
        return W

    def _tell(self, W: np.ndarray, fitness: np.ndarray, failed: np.ndarray) -> None:
        assert self.Z_ is not None
        f = fitness[:, 0]
        if self.with_start_:
            self.start_f_ = float(f[0])
            f = f[1:]
            self.with_start_ = False
        with self.rng_.active():
            self.es_.tell(list(self.Z_), f.tolist())
        self.Z_ = None
