"""An analytic lower level with a closed-form Pareto front, for tests and docs.

The "model" is a point ``x`` in R^dim; objective ``i`` is the squared distance
``J_i = ||x - a_i||^2`` to an anchor ``a_i`` (``toy_distance``).  Its Pareto
set is the convex hull of the anchors.  With two anchors ``a_1 = (0, 0)``,
``a_2 = (1, 0)`` the front is ``sqrt(J_1) + sqrt(J_2) = 1`` and the weighted
Chebyshev solution for ``w`` (normalised objectives, utopia 0, nadir 1) is
``x = (s, 0)`` with ``s = sqrt(w_2) / (sqrt(w_1) + sqrt(w_2))``.

The ``toy_analytic`` solver solves the scalarised problem with IPOPT through
CasADi, exactly as a collocation solver would (weights and normalisation are
NLP parameters, so the NLP is built once per worker).  Its trajectory carries
a cycle signal ``curve`` (``x_k * sin(2 pi p / 100 + k)`` over percent ``p``)
so that deviation metrics and reference files can be exercised on it
(quantities ``toy_x0``, ``toy_x1``...).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from paretogait.cache import worker_cache
from paretogait.interfaces import (
    Model,
    Objective,
    Problem,
    ReferenceMap,
    SignalInfo,
    Solver,
)
from paretogait.records import SolveResult, Trajectory

__all__ = ["ToyPointModel", "ToyDistance", "ToyAnalyticSolver", "chebyshev_two_anchor"]


class ToyPointModel(Model):
    """A point in R^dim with one signal ``x``; capabilities ``{"analytic"}``."""

    capabilities = frozenset({"analytic"})

    def __init__(self, *, dim: int = 2, lower: float = -10.0, upper: float = 10.0) -> None:
        if dim < 1:
            raise ValueError(f"The 'dim' parameter of toy_point must be >= 1; got {dim}")
        self.dim = dim
        self.lower = lower
        self.upper = upper

    def labels(self) -> tuple[str, ...]:
        return tuple(f"x{k}" for k in range(self.dim))

    def _signals(self) -> Mapping[str, SignalInfo]:
        return {
            "x": SignalInfo("x", "1", self.labels(), "the decision point"),
            "curve": SignalInfo("curve", "1", self.labels(), "cycle signal x_k sin(2 pi p/100 + k)"),
        }

    def reference_maps(self) -> dict[str, ReferenceMap]:
        return {
            f"toy_{lab}": ReferenceMap(f"toy_{lab}", "curve", lab, "1") for lab in self.labels()
        }

    def curve(self, x: np.ndarray, percent: np.ndarray) -> np.ndarray:
        """Cycle signal of the point: row k is ``x_k * sin(2 pi p / 100 + k)``."""
        k = np.arange(self.dim)[:, None]
        return np.asarray(x, dtype=float)[:, None] * np.sin(2 * np.pi * percent[None, :] / 100 + k)


class ToyDistance(Objective):
    """Squared distance of the toy point to ``anchor`` (terminal)."""

    kind = "terminal"
    signals = ("x",)
    per_distance = False

    def __init__(self, *, anchor: list[float]) -> None:
        self.anchor = anchor

    @classmethod
    def example_params(cls) -> dict[str, Any]:
        return {"anchor": [0.0, 0.0]}

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        import casadi as ca

        x = s["x"]
        if x.shape[0] != len(self.anchor):
            raise ValueError(
                f"toy_distance: anchor has {len(self.anchor)} entries, the point has {x.shape[0]}"
            )
        return ca.sumsqr(x - ca.DM(self.anchor))


class ToyAnalyticSolver(Solver):
    """Solves the scalarised toy problem with IPOPT.

    ``delay`` (seconds) is added to every solve to stand for a real solver's
    time (used by the kill/resume test); ``log_path``, when set, gets one
    line per solve, ``anchor|search w_1 ... w_n`` (so tests can prove
    nothing is solved twice); ``max_iter`` is IPOPT's iteration limit (0 makes solves fail).
    """

    requires = frozenset({"analytic"})

    def __init__(self, *, delay: float = 0.0, log_path: str | None = None,
                 max_iter: int = 200, tol: float = 1e-10) -> None:
        if delay < 0:
            raise ValueError(f"The 'delay' parameter of toy_analytic must be >= 0; got {delay}")
        self.delay = delay
        self.log_path = log_path
        self.max_iter = max_iter
        self.tol = tol

    def _build(self, problem: Problem) -> dict[str, Any]:
        import casadi as ca

        model = problem.model
        assert isinstance(model, ToyPointModel)
        n = problem.n_obj
        x = ca.SX.sym("x", model.dim)
        t = ca.SX.sym("t")
        w = ca.SX.sym("w", n)
        utopia = ca.SX.sym("utopia", n)
        span = ca.SX.sym("span", n)
        J = [obj.integrand({"x": x}) for obj in problem.objectives]
        Jn = [(J[i] - utopia[i]) / span[i] for i in range(n)]
        scal = problem.scalarization
        f, cons = scal.formulate(Jn, w, t if scal.uses_epigraph else None)
        X = ca.vertcat(x, t) if scal.uses_epigraph else x
        g = ca.vertcat(*cons) if cons else ca.SX(0, 1)
        nlp = {"x": X, "p": ca.vertcat(w, utopia, span), "f": f, "g": g}
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.sb": "yes",
            "ipopt.max_iter": self.max_iter,
            "ipopt.tol": self.tol,
        }
        solver = ca.nlpsol("toy", "ipopt", nlp, opts)
        return {"solver": solver, "J": ca.Function("J", [x], [ca.vertcat(*J)]),
                "n_g": len(cons), "epigraph": scal.uses_epigraph}

    def _solve(self, problem: Problem, w: np.ndarray, *, warm_start: SolveResult | None,
               seed: int, normalize: bool) -> SolveResult:
        key = ("toy_analytic", problem.token or id(problem), repr(self.get_params()))
        built = worker_cache(key, lambda: self._build(problem))
        model = problem.model
        assert isinstance(model, ToyPointModel)
        if self.delay:
            time.sleep(self.delay)
        norm = problem.normalization
        p = np.concatenate([w, norm.utopia, norm.span]) if normalize else np.concatenate(
            [w, np.zeros(problem.n_obj), np.ones(problem.n_obj)]
        )
        x0 = np.zeros(model.dim)
        if warm_start is not None and "x" in warm_start.solution:
            x0 = np.asarray(warm_start.solution["x"], dtype=float)
        X0 = np.append(x0, 0.0) if built["epigraph"] else x0
        lbx = np.full(X0.size, model.lower)
        ubx = np.full(X0.size, model.upper)
        if built["epigraph"]:
            lbx[-1], ubx[-1] = -np.inf, np.inf
        sol = built["solver"](x0=X0, p=p, lbx=lbx, ubx=ubx, lbg=-np.inf, ubg=0.0)
        stats = built["solver"].stats()
        if self.log_path:
            with open(self.log_path, "a", encoding="utf-8") as fh:
                role = "anchor" if not normalize else "search"
                fh.write(role + " " + " ".join(f"{v:.12g}" for v in w) + "\n")
        status = str(stats.get("return_status", ""))
        iters = int(stats.get("iter_count", 0))
        X = np.asarray(sol["x"]).ravel()
        x = X[: model.dim]
        F = np.asarray(built["J"](x)).ravel()
        if not stats.get("success", False):
            return SolveResult.failed(f"IPOPT: {status}", status=status, iterations=iters)
        percent = np.linspace(0.0, 100.0, 101)
        traj = Trajectory(
            time=np.array([0.0, 1.0]),
            signals={"x": np.column_stack([x, x])},
            distance=1.0,
            labels={"x": model.labels(), "curve": model.labels()},
            units={"x": "1", "curve": "1"},
            percent=percent,
            cycle={"curve": model.curve(x, percent)},
        )
        return SolveResult(state="COMPLETE", F=F, status=status, message="", iterations=iters,
                           trajectory=traj, solution={"x": x})


def chebyshev_two_anchor(w: np.ndarray) -> np.ndarray:
    """Closed-form Chebyshev objective vector of the two-anchor toy ((0,0), (1,0))."""
    w1, w2 = float(w[0]), float(w[1])
    s = np.sqrt(w2) / (np.sqrt(w1) + np.sqrt(w2))
    return np.array([s**2, (1 - s) ** 2])
