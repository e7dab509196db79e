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
(quantities ``toy_x0``, ``toy_x1``...), and one ``info`` figure, ``x_norm``
(``||x||``), so that solver figures are exercised too.

:func:`twin_reference` writes a twin-experiment reference: the ``curve``
the toy predicts at known weights, as a tidy CSV with a constant SD.  The
quick-start study's ``data/references/toy_twin.csv`` is one (see
``data/references/README.md``).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Annotated, Any

import numpy as np
from pydantic import Field

from paretogait.cache import worker_cache
from paretogait.errors import InputError
from paretogait.interfaces import (
    Model,
    Normalization,
    Objective,
    Problem,
    ReferenceMap,
    Scalarization,
    SignalInfo,
    Solver,
)
from paretogait.records import SolveResult, Trajectory

__all__ = [
    "TOY_PROBLEM",
    "TOY_PROBLEM_THREE",
    "TOY_STUDY",
    "ToyAnalyticSolver",
    "ToyDistance",
    "ToyPointModel",
    "ToySum",
    "chebyshev_two_anchor",
    "twin_point",
    "twin_reference",
]


#: Largest toy dimension (the NLP and its signals grow with it).
MAX_DIM = 1000
#: The two-anchor toy problem of a study file (model and objectives): the body
#: that the test suite's toy study texts share (``tests/conftest.py``).
TOY_PROBLEM = """
[model]
name = "toy_point"

[[objectives]]
name = "toy_distance"
anchor = [0.0, 0.0]

[[objectives]]
name = "toy_distance"
anchor = [1.0, 0.0]
"""

#: :data:`TOY_PROBLEM` with a third objective (anchor ``[0, 1]``): three objectives on the plane.
TOY_PROBLEM_THREE = TOY_PROBLEM + """
[[objectives]]
name = "toy_distance"
anchor = [0.0, 1.0]
"""

#: The smallest complete toy study: :data:`TOY_PROBLEM`, the analytic solver, a lattice search.
TOY_STUDY = TOY_PROBLEM + """
[solver]
name = "toy_analytic"

[search]
name = "lattice"
divisions = 4
"""


class ToyPointModel(Model):
    """A point in R^dim with one signal ``x``; capabilities ``{"analytic"}``."""

    capabilities = frozenset({"analytic"})

    def __init__(self, *, dim: Annotated[int, Field(ge=1, le=MAX_DIM)] = 2,
                 lower: float = -10.0, upper: float = 10.0) -> None:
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

    def __init__(self, *,
                 anchor: Annotated[list[float], Field(min_length=1, max_length=MAX_DIM)]) -> None:
        self.anchor = anchor

    @classmethod
    def example_params(cls) -> dict[str, Any]:
        return {"anchor": [0.0, 0.0]}

    def check_model(self, model: Model) -> None:
        super().check_model(model)
        dim = getattr(model, "dim", None)
        if isinstance(dim, int) and dim != len(self.anchor):
            raise InputError(
                f"toy_distance: anchor has {len(self.anchor)} entries, the model's point "
                f"has {dim} (model.dim)"
            )

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        import casadi as ca

        x = s["x"]
        if x.shape[0] != len(self.anchor):
            raise ValueError(
                f"toy_distance: anchor has {len(self.anchor)} entries, the point has {x.shape[0]}"
            )
        return ca.sumsqr(x - ca.DM(self.anchor))


class ToySum(Scalarization):
    """``sum_i w_i Jn_i``: a scalarisation the core's own test helpers use (no built-in plugin needed)."""

    def __init__(self) -> None:
        pass

    def _formulate(self, Jn: list[Any], w: list[Any], t: Any) -> tuple[Any, list[Any]]:
        return sum(wi * ji for wi, ji in zip(w, Jn)), []


class ToyAnalyticSolver(Solver):
    """Solves the scalarised toy problem with IPOPT.

    ``delay`` (seconds) is added to every solve to stand for a real solver's
    time (used by the kill/resume test); ``log_path``, when set, gets one
    line per solve, ``anchor|search w_1 ... w_n`` (so tests can prove
    nothing is solved twice); ``max_iter`` is IPOPT's iteration limit (0 makes solves fail).
    """

    requires = frozenset({"analytic"})

    def __init__(self, *, delay: Annotated[float, Field(ge=0, le=3600)] = 0.0,
                 log_path: str | None = None,
                 max_iter: Annotated[int, Field(ge=0, le=100_000)] = 200,
                 tol: Annotated[float, Field(gt=0)] = 1e-10) -> None:
        self.delay = delay
        self.log_path = log_path
        self.max_iter = max_iter
        self.tol = tol

    def check_model(self, model: Model) -> None:
        super().check_model(model)
        lower, upper = getattr(model, "lower", None), getattr(model, "upper", None)
        if isinstance(lower, (int, float)) and isinstance(upper, (int, float)) \
                and not lower < upper:
            raise InputError(
                f"toy_analytic: the model's bounds must satisfy lower < upper; got "
                f"lower = {lower}, upper = {upper}"
            )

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
                           trajectory=traj, solution={"x": x},
                           info={"x_norm": float(np.linalg.norm(x))})


def chebyshev_two_anchor(w: np.ndarray) -> np.ndarray:
    """Closed-form Chebyshev objective vector of the two-anchor toy ((0,0), (1,0))."""
    w1, w2 = float(w[0]), float(w[1])
    s = np.sqrt(w2) / (np.sqrt(w1) + np.sqrt(w2))
    return np.array([s**2, (1 - s) ** 2])


def twin_point(w: Sequence[float], anchors: Sequence[Sequence[float]], *,
               scalarization: str = "chebyshev") -> np.ndarray:
    """The toy's solution at weights ``w``, as a study with these anchors finds it.

    Objective ``i`` is ``toy_distance`` to ``anchors[i]``; the normalisation
    is the study default (``kind = "anchors"``), which for this problem is
    known in closed form: the weighted-sum solve at ``w = e_i`` is the anchor
    itself, so ``A[i, j] = ||a_i - a_j||^2``, utopia ``min_i A[i, j]``, nadir
    ``max_i A[i, j]``.  The scalarised problem is then solved with
    ``toy_analytic`` from ``x = 0`` (no warm start), as in a study.

    >>> twin_point([0.5, 0.5], [[0.0, 0.0], [1.0, 0.0]]).round(6).tolist()
    [0.5, 0.0]
    """
    from paretogait import registry

    a = np.asarray(anchors, dtype=float)
    if a.ndim != 2 or len(a) < 1:
        raise InputError(f"anchors must be a list of points; got {anchors!r}")
    dim = a.shape[1]
    A = ((a[:, None, :] - a[None, :, :]) ** 2).sum(axis=2)
    model = ToyPointModel(dim=dim)
    model.plugin_name = "toy_point"
    objectives = []
    for anchor in a:
        obj = ToyDistance(anchor=anchor.tolist())
        obj.plugin_name = "toy_distance"
        objectives.append(obj)
    scal = registry.create("scalarizations", scalarization, {}, where="scalarization")
    problem = Problem(model=model, objectives=objectives, scalarization=scal,
                      normalization=Normalization(A.min(axis=0), A.max(axis=0)),
                      token=f"twin:{scalarization}:{a.tolist()!r}")
    result = ToyAnalyticSolver().solve(problem, np.asarray(w, dtype=float))
    if result.state != "COMPLETE":
        raise InputError(f"the toy solve at w = {list(w)} failed: {result.message}")
    return np.asarray(result.solution["x"], dtype=float)


def twin_reference(w: Sequence[float], anchors: Sequence[Sequence[float]], *,
                   sd: float = 0.1, percent: Sequence[float] | None = None,
                   scalarization: str = "chebyshev", digits: int = 9) -> str:
    """A twin-experiment reference: the toy's ``curve`` predicted at weights ``w``.

    Returns the text of a tidy CSV (``quantity,unit,percent_gait_cycle,mean,sd``)
    with one quantity ``toy_x<k>`` per coordinate of the point
    (:func:`twin_point`), on ``percent`` (default 0, 1, ..., 100), with the
    constant SD ``sd``.  Means are written with ``digits`` significant digits,
    so that the text does not depend on the last bits of the solve.  A study
    with these anchors and ``rms_sd`` over the ``toy_x<k>`` quantities has
    its smallest deviation (about 0) at ``w``.

    >>> text = twin_reference([0.5, 0.5], [[0.0, 0.0], [1.0, 0.0]], percent=[0, 25])
    >>> print(text, end="")
    quantity,unit,percent_gait_cycle,mean,sd
    toy_x0,1,0,0,0.1
    toy_x0,1,25,0.5,0.1
    toy_x1,1,0,0,0.1
    toy_x1,1,25,0,0.1
    """
    if not sd > 0:
        raise InputError(f"The 'sd' parameter of twin_reference must be > 0; got {sd}")
    x = twin_point(w, anchors, scalarization=scalarization)
    p = np.linspace(0.0, 100.0, 101) if percent is None else np.asarray(percent, dtype=float)
    model = ToyPointModel(dim=x.size)
    curve = model.curve(x, p)
    lines = ["quantity,unit,percent_gait_cycle,mean,sd"]
    for k, label in enumerate(model.labels()):
        for i, pc in enumerate(p):
            mean = float(f"{curve[k, i]:.{digits}g}") + 0.0  # -0 -> 0
            lines.append(f"toy_{label},1,{pc:g},{mean:.{digits}g},{sd:g}")
    return "\n".join(lines) + "\n"
