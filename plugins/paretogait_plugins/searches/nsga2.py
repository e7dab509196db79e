"""The ``nsga2`` search: pymoo's NSGA-II over the weights, deviation terms as objectives.

Where ``pattern_search`` and ``cmaes`` minimise the summed deviation of
seed 000 (equation 4), NSGA-II keeps the deviation terms apart (``dev_ja``,
``dev_grf``, ``dev_tq``, or whatever ``[[reference.metrics]]`` lists; at
least two) and searches the weights whose predictions are non-dominated in
**deviation space**: which weights trade joint-angle agreement against
ground-reaction-force agreement.  The study file stores that front
(``/pareto/deviation``) and ``paretogait study show`` prints it.

It runs pymoo's NSGA-II (Deb et al. 2002) through pymoo's ask-and-tell
interface: each generation (``pop_size`` weight vectors) is asked as one
batch.  pymoo's decision vector ``x`` lies in ``[0, 1]^n``; a repair
operator maps every ``x`` onto the simplex (``w = x / sum(x)``, equal
weights for ``x = 0``) inside pymoo, so the population pymoo keeps holds the
weights actually evaluated.

A **failed** evaluation is handed to pymoo as infeasible: one inequality
constraint ``g = 1 > 0`` (``g = -1`` for a completed one), so pymoo's
constraint domination ranks it behind every completed evaluation; its
objective values are the study's penalty, which the constraint makes
irrelevant.

Stop reasons: ``"budget"`` (the next generation would exceed
``max_evaluations``).  Deterministic given ``seed`` (pymoo's own generator,
seeded; NumPy's global state is swapped in and out around pymoo like
``cmaes`` does, for pymoo versions that draw from it).

Example::

    [search]
    name = "nsga2"
    pop_size = 12
    max_evaluations = 96
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import Field

from paretogait.errors import InputError
from paretogait.interfaces import Search

from ._random import GlobalRandomStream

__all__ = ["Nsga2", "to_simplex"]


def to_simplex(X: np.ndarray) -> np.ndarray:
    """Rows of ``X`` (entries in [0, 1]) scaled to sum to 1; a zero row becomes equal weights."""
    X = np.clip(np.atleast_2d(np.asarray(X, dtype=float)), 0.0, 1.0)
    s = X.sum(axis=1, keepdims=True)
    n = X.shape[1]
    return np.where(s > 1e-12, X / np.where(s > 1e-12, s, 1.0), 1.0 / n)


class Nsga2(Search):
    """NSGA-II on the weights with every deviation term as an objective.

    Parameters
    ----------
    pop_size:
        Population size, asked as one batch per generation (default 12, >= 4).
    max_evaluations:
        The budget: at most this many weight vectors are asked (default 96).
    """

    needs_fitness = True
    n_fit = "any"
    min_fit = 2

    def __init__(self, *, pop_size: Annotated[int, Field(ge=4)] = 12,
                 max_evaluations: Annotated[int, Field(ge=1)] = 96) -> None:
        self.pop_size = pop_size
        self.max_evaluations = max_evaluations

    @classmethod
    def example_params(cls) -> dict[str, Any]:
        return {"pop_size": 6, "max_evaluations": 30}

    @property
    def budget_(self) -> int:
        return int(self.max_evaluations)

    def _start(self, n_obj: int, seed: int) -> None:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.problem import Problem
        from pymoo.core.repair import Repair

        if n_obj < 2:
            raise InputError("search 'nsga2' needs at least two objectives to weigh")

        class SimplexRepair(Repair):
            def _do(self, problem: Any, X: np.ndarray, **kwargs: Any) -> np.ndarray:
                return to_simplex(X)

        self.problem_ = Problem(n_var=n_obj, n_obj=self.n_fit_, n_ieq_constr=1,
                                xl=np.zeros(n_obj), xu=np.ones(n_obj))
        self.rng_ = GlobalRandomStream(seed)
        with self.rng_.active():
            self.algorithm_ = NSGA2(pop_size=int(self.pop_size), repair=SimplexRepair(),
                                    eliminate_duplicates=True)
            self.algorithm_.setup(self.problem_, termination=("n_eval", 10**9), seed=int(seed),
                                  verbose=False)
        self.pop_: Any = None
        self.asked_count_ = 0

    def _ask(self) -> np.ndarray:
        if self.stop_reason_:
            return np.zeros((0, self.n_obj_))
        with self.rng_.active():
            pop = self.algorithm_.ask()
        if pop is None or len(pop) == 0:
            self.stop_reason_ = "finished"
            return np.zeros((0, self.n_obj_))
        if self.asked_count_ + len(pop) > self.max_evaluations:
            self.stop_reason_ = "budget"
            return np.zeros((0, self.n_obj_))
        self.pop_ = pop
        self.asked_count_ += len(pop)
        return to_simplex(pop.get("X"))

    def _tell(self, W: np.ndarray, fitness: np.ndarray, failed: np.ndarray) -> None:
        from pymoo.core.evaluator import Evaluator
        from pymoo.problems.static import StaticProblem

        G = np.where(failed, 1.0, -1.0)[:, None]
        with self.rng_.active():
            Evaluator().eval(StaticProblem(self.problem_, F=fitness, G=G), self.pop_)
            self.algorithm_.tell(infills=self.pop_)
        self.pop_ = None
