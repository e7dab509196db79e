"""The ``collocation`` lower-level solver: predictive gait by direct collocation.

Seed 000, section II.A: a symmetric half gait cycle at a prescribed average
speed, free duration, implicit skeleton dynamics (Falisse et al. 2019), the
objectives of the study normalised and divided by the distance travelled,
combined by the study's scalarisation (weighted Chebyshev by default), solved
by IPOPT through CasADi with exact second derivatives.  See
``transcription.py`` for the NLP and ``cycle.py`` for the record.

The NLP is built once per worker process and study (weights and
normalisation are NLP parameters); a warm start from the nearest evaluated
weights reuses its primal and dual solution.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field

from paretogait.cache import worker_cache
from paretogait.errors import InputError
from paretogait.interfaces import Problem, Solver
from paretogait.records import SolveResult

from .cache import compiled_entry_ready
from .guess import GUESSES, initial_guess
from .transcription import SCHEMES, Transcription, build_transcription

__all__ = ["Collocation"]

_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


#: Largest mesh (a half cycle of 2000 intervals is about 170,000 NLP variables for gait2d;
#: the limit keeps a typo from allocating until the machine gives out).
MAX_MESH_INTERVALS = 2000
#: Largest IPOPT iteration limit (the slowest anchor solve needs about 1000).
MAX_ITERATIONS = 100_000


def _ordered_duration(d: list[float]) -> list[float]:
    if not 0 < d[0] < d[1]:
        raise ValueError(f"must be [min, max] with 0 < min < max (s); got {d}")
    return d


#: Bounds ``[min, max]`` of the half-cycle duration (s).
Duration = Annotated[list[float], Field(min_length=2, max_length=2), AfterValidator(_ordered_duration)]


class Collocation(Solver):
    """Direct-collocation predictive gait (CasADi + IPOPT).

    Settings:

    * ``speed`` (m/s, > 0): prescribed average forward speed.
    * ``mesh_intervals``: mesh intervals of the half cycle (Falisse: 50).
    * ``scheme``: ``"trapezoidal"`` (default) or ``"hermite_simpson"`` (separated, the
      midpoint excitations tied to their nodes' mean).
    * ``duration``: bounds of the half-cycle duration in s.
    * ``guess``: ``"standing"``, ``"random"`` (seeded), ``"reference"``
      (joint angles of the study's reference data) or ``"auto"`` (the
      reference when the study has one with joint angles, else standing).
    * ``starts``: a multi-start, the initial guesses of a cold solve, tried
      in turn; the solve keeps the lowest NLP objective (Falisse et al.
      2019 started from a data-informed and a quasi-random guess and kept
      the better).  Entries: the ``guess`` kinds (``"random"`` entries get
      seeds ``seed``, ``seed + 1``, ...) and ``"corridor"``: the
      reference guess solved with ``corridor_quantities`` held to the
      reference mean +- ``corridor_sd`` SD at every node, then released
      (the free problem warm-started from it; a data-informed, dynamically
      consistent guess, as OpenSim Moco's example2DWalking starts its
      prediction from a tracking solution).  ``None`` (default): the one
      ``guess``.  Warm starts (a study's later solves) use their warm start
      only; one that fails is solved once more from the same point, cold (the
      adaptive barrier, no multipliers; ``info["cold_fallback"]`` 1).  With
      several starts ``info["start"]`` is the index of the kept one in
      ``starts``, ``info["start_<i>_objective"]`` (NaN: failed) and
      ``info["start_<i>_iterations"]`` each start's.
    * ``corridor_quantities``: the reference quantities (joint angles the
      model maps) that a ``"corridor"`` start holds, e.g.
      ``["hip_flexion", "knee_angle", "ankle_angle"]``; ``corridor_sd``
      its half-width in reference SDs (default 1).
    * ``tol``, ``max_iter``, ``hessian`` (``"exact"`` or
      ``"limited-memory"``): IPOPT settings (``tol`` also its
      ``constr_viol_tol``; default 1e-6: at 1e-4 warm-started solves with a
      small objective stopped 25-30 % above their optimum, docs/collocation.md,
      "Tolerance").
    * ``mu_max``: IPOPT's ``mu_max``, the largest barrier parameter its
      adaptive strategy may choose in a cold solve (``None``: IPOPT's
      default, 1e5).  Some problems drive the adaptive barrier to its
      maximum in the first iterations, where IPOPT then creeps with dual
      infeasibilities of 1e11-1e13 for thousands of iterations; 0.1 keeps it
      out of that phase (docs/collocation.md, "Barrier parameter").
    * ``regularization``: weight of the mean-squared (scaled) joint
      acceleration term added to every scalarised objective, so that
      objectives that do not involve those controls stay well posed
      (docs/collocation.md).
    * ``torque_regularization``: weight of the mean-squared torque-actuator
      excitation term (lumbar, arms); ``None``: the value of
      ``regularization``.  No seed objective involves the lumbar actuator, so
      the gait studies set 1.0 (docs/collocation.md, "Physiology").
    * ``contact_threshold`` (N): vertical force above which a foot is in
      contact (gait events, stance fraction).
    * ``min_activation``: lower bound of every muscle activation and
      excitation (Falisse et al. 2019: 0.05; default 0.01).
    * ``grf_penalty``, ``grf_limit`` (BW): weight of a term added to every
      scalarised objective, the half-cycle mean of the squared smooth excess
      of each foot's vertical GRF over ``grf_limit`` (SCONE's
      ``MeasureGait10Grf``: 1.4 BW); 0 (default) adds nothing
      (docs/physiology.md).
    * ``passive_penalty``: weight of a term added to every scalarised
      objective, the half-cycle mean of the squared passive joint torques per
      body weight (``sum_k (tau_passive,k / (m g))**2``, m^2; Falisse et al.
      2019's passive-torque term w4, which keeps the joints off their limit
      torques); 0 (default) adds nothing.
    """

    requires = frozenset({"casadi"})

    def __init__(self, *, speed: Annotated[float, Field(gt=0)] = 1.33,
                 mesh_intervals: Annotated[int, Field(ge=2, le=MAX_MESH_INTERVALS)] = 50,
                 scheme: Literal[SCHEMES] = "trapezoidal",
                 duration: Duration | None = None,
                 guess: Literal[("auto", *GUESSES)] = "auto",
                 starts: Annotated[list[Literal[("auto", *GUESSES, "corridor")]],
                                   Field(min_length=1, max_length=16)] | None = None,
                 corridor_quantities: Annotated[list[str], Field(min_length=1)] | None = None,
                 corridor_sd: Annotated[float, Field(gt=0)] = 1.0,
                 tol: Annotated[float, Field(gt=0, lt=1)] = 1e-6,
                 max_iter: Annotated[int, Field(ge=1, le=MAX_ITERATIONS)] = 2000,
                 hessian: Literal["exact", "limited-memory"] = "exact",
                 mu_max: Annotated[float, Field(gt=0)] | None = None,
                 regularization: Annotated[float, Field(ge=0)] = 1e-3,
                 torque_regularization: Annotated[float, Field(ge=0)] | None = None,
                 contact_threshold: Annotated[float, Field(gt=0)] = 20.0,
                 min_activation: Annotated[float, Field(ge=0, lt=1)] = 0.01,
                 grf_penalty: Annotated[float, Field(ge=0)] = 0.0,
                 passive_penalty: Annotated[float, Field(ge=0)] = 0.0,
                 grf_limit: Annotated[float, Field(gt=0)] = 1.4,
                 print_level: Annotated[int, Field(ge=0, le=12)] = 0) -> None:
        self.speed = speed
        self.mesh_intervals = mesh_intervals
        self.scheme = scheme
        self.duration = duration
        self.guess = guess
        self.starts = starts
        self.corridor_quantities = corridor_quantities
        self.corridor_sd = corridor_sd
        self.tol = tol
        self.max_iter = max_iter
        self.hessian = hessian
        self.regularization = regularization
        self.torque_regularization = torque_regularization
        self.contact_threshold = contact_threshold
        self.min_activation = min_activation
        self.grf_penalty = grf_penalty
        self.passive_penalty = passive_penalty
        self.mu_max = mu_max
        self.grf_limit = grf_limit
        self.print_level = print_level

    @classmethod
    def check_settings(cls, settings: dict[str, Any]) -> None:
        if "corridor" in (settings.get("starts") or ()) and not settings.get("corridor_quantities"):
            raise ValueError("corridor_quantities: a \"corridor\" start needs the reference quantities "
                             "it holds, e.g. [\"hip_flexion\", \"knee_angle\", \"ankle_angle\"]")

    # ----------------------------------------------------------------- build
    def duration_bounds(self) -> tuple[float, float]:
        if self.duration is not None:
            return float(self.duration[0]), float(self.duration[1])
        return (0.2, 0.8)

    def _bounds(self, model: Any) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray],
                                           np.ndarray, np.ndarray]:
        lay = model.layout()
        nq, nm, na = lay.nq, lay.nm, lay.na
        ql, qu = lay.bounds()
        v = float(self.speed)
        T_max = self.duration_bounds()[1]
        base = lay.base
        itx, ity, itilt = (lay.index(n) for n in (base.forward, base.vertical, base.orientation))
        ql[itx], qu[itx] = -0.5, v * T_max + 0.5
        ql[ity], qu[ity] = base.height_range
        ql[itilt], qu[itilt] = base.orientation_range
        vl, vu = np.full(nq, -20.0), np.full(nq, 20.0)
        vl[itx], vu[itx] = 0.0, 3.0 * v + 1.0  # never backwards (cf. Moco PR 4262)
        vl[ity], vu[ity] = -3.0, 3.0
        al, au = np.full(nm, float(self.min_activation)), np.ones(nm)
        tl, tu = -np.ones(na), np.ones(na)
        sl, su, ss, sdl, sdu, sds = lay.muscle_state_bounds()  # the model's extra muscle states (may be none)
        xl = np.concatenate([ql, vl, al, tl, sl])
        xu = np.concatenate([qu, vu, au, tu, su])
        accl, accu = np.full(nq, -500.0), np.full(nq, 500.0)
        for i in (itx, ity):
            accl[i], accu[i] = -100.0, 100.0
        ul = np.concatenate([accl, al, tl, sdl])
        uu = np.concatenate([accu, au, tu, sdu])
        xs = np.concatenate([lay.scales(), np.full(nq, 5.0), np.ones(nm), np.ones(na), ss])
        xs[itx] = max(v * T_max, 0.5)
        us = np.concatenate([np.full(nq, 50.0), np.ones(nm), np.ones(na), sds])
        return (xl, xu), (ul, uu), xs, us

    def _build(self, problem: Problem) -> dict[str, Any]:
        import casadi as ca

        xb, ub, xs, us = self._bounds(problem.model)
        tr = build_transcription(
            problem, speed=float(self.speed), mesh_intervals=self.mesh_intervals,
            scheme=self.scheme, duration=self.duration_bounds(),
            regularization=self.regularization,
            torque_regularization=self.torque_regularization,
            grf_penalty=float(self.grf_penalty), grf_limit=float(self.grf_limit),
            passive_penalty=float(self.passive_penalty),
            x_bounds=xb, u_bounds=ub,
            x_scale=xs, u_scale=us,
        )
        base = {
            "print_time": False,
            "record_time": True,
            "ipopt.print_level": self.print_level,
            "ipopt.sb": "yes",
            "ipopt.tol": self.tol,
            "ipopt.constr_viol_tol": self.tol,
            # IPOPT's "acceptable" stop (Solved_To_Acceptable_Level) for a solve that creeps
            # without reaching tol: 15 iterations in a row within a hundred times tol whose
            # objective changes by less than 1e-6 (relative) each, so a solve still descending
            # never stops there (docs/collocation.md, "Tolerance")
            "ipopt.acceptable_tol": 100 * self.tol,
            "ipopt.acceptable_constr_viol_tol": 100 * self.tol,
            "ipopt.acceptable_obj_change_tol": 1e-6,
            "ipopt.acceptable_iter": 15,
            "ipopt.max_iter": self.max_iter,
            "ipopt.linear_solver": "mumps",
            # METIS ordering: 2-3x less fill than MUMPS' default on these KKT systems
            "ipopt.mumps_pivot_order": 5,
            "ipopt.mu_strategy": "adaptive",
            "ipopt.hessian_approximation": self.hessian,
            "ipopt.print_timing_statistics": "yes" if self.print_level >= 5 else "no",
        }
        if self.mu_max is not None:
            base["ipopt.mu_max"] = float(self.mu_max)
        cold = ca.nlpsol("collocation", "ipopt", tr.nlp, {**base, **tr.derivatives})
        built = {"tr": tr, "cold": cold, "base": base, "warm": None}
        # a study warm-starts every solve after the first: build that instance
        # now, with the set-up, from the cold instance's derivatives (~2 s)
        self._warm_solver(built)
        return built

    def _warm_solver(self, built: dict[str, Any]) -> Any:
        import casadi as ca

        if built["warm"] is None:
            cold = built["cold"]
            opts = dict(built["base"])
            # reuse the cold instance's derivative functions: building them again
            # (the SX Hessian) would cost as much as the first NLP build
            opts.update({
                "grad_f": cold.get_function("nlp_grad_f"),
                "jac_g": cold.get_function("nlp_jac_g"),
                "hess_lag": cold.get_function("nlp_hess_l"),
            })
            opts.update({
                "ipopt.warm_start_init_point": "yes",
                "ipopt.warm_start_bound_push": 1e-6,
                "ipopt.warm_start_slack_bound_push": 1e-6,
                "ipopt.warm_start_mult_bound_push": 1e-6,
                # start the barrier near the previous optimum: 19 instead of 69
                # iterations after a change of weights of 0.1 (docs/benchmarks.md)
                "ipopt.mu_init": 1e-6,
                "ipopt.mu_strategy": "monotone",
            })
            built["warm"] = ca.nlpsol("collocation_warm", "ipopt", built["tr"].nlp, opts)
        return built["warm"]

    def transcription(self, problem: Problem) -> Transcription:
        """The (cached) transcription of ``problem`` in this process."""
        return self._cached(problem)["tr"]

    def _cached(self, problem: Problem) -> dict[str, Any]:
        key = ("collocation", problem.token or id(problem), repr(self.get_params()))
        return worker_cache(key, lambda: self._build(problem))

    def initial_guess(self, problem: Problem, tr: Transcription,
                      seed: int, kind: str | None = None) -> tuple[np.ndarray, np.ndarray, float]:
        """States, controls and half-cycle duration of the initial guess (``kind``: default ``guess``)."""
        lo, hi = self.duration_bounds()
        T = float(np.clip(0.55 if self.speed < 2.0 else 0.35, lo, hi))
        ref = getattr(problem, "reference", None)
        kind = self.guess if kind is None else kind
        if kind == "auto":
            has_angles = ref is not None and any(
                m.signal == "q" and m.quantity in ref for m in problem.model.reference_maps().values()
            )
            kind = "reference" if has_angles else "standing"
        X, U = initial_guess(kind, problem.model, N=tr.N, speed=float(self.speed), T=T,
                             seed=seed, reference=ref)
        return X, U, T

    # ----------------------------------------------------------------- solve
    def _solve(self, problem: Problem, w: np.ndarray, *, warm_start: SolveResult | None,
               seed: int, normalize: bool) -> SolveResult:
        from .cycle import build_trajectory

        built = self._cached(problem)
        if compiled_entry_ready(built["tr"]):
            built.update(self._build(problem))  # compiled derivatives now in the persistent cache
        tr: Transcription = built["tr"]
        norm = problem.normalization
        n = problem.n_obj
        sol_in = warm_start.solution if warm_start is not None else {}
        warm = sol_in.get("V") is not None and np.asarray(sol_in["V"]).size == tr.n_var
        p_unit = np.concatenate([w, np.zeros(n), np.ones(n)])
        if warm:
            kinds = ["warm"]
            x0s = [np.asarray(sol_in["V"], dtype=float)]  # _ipopt works on a copy
        else:
            kinds = list(self.starts or [self.guess])
            if "corridor" in kinds and getattr(problem, "reference", None) is None:
                raise InputError("solver.starts: a \"corridor\" start needs the study's [reference] data")
            x0s, r = [], 0
            for kind in kinds:
                X, U, T = self.initial_guess(problem, tr, seed + r, "reference" if kind == "corridor" else kind)
                r += kind == "random"
                x0s.append(tr.pack(X, U, T, p_unit))
        if normalize:
            p = np.concatenate([w, norm.utopia, norm.span])
        else:
            # raw objectives (anchor solves): divide each by its value at the first
            # start, which leaves the minimiser unchanged but gives IPOPT an
            # objective of order one (the same p for every start: comparable optima)
            tr.fill_accumulators(x0s[0], p_unit)
            J0 = np.abs(np.asarray(tr.J_function(x0s[0], p_unit)).ravel())
            p = np.concatenate([w, np.zeros(n), np.where(J0 > 1e-12, J0, 1.0)])
        multipliers = None
        if warm and np.asarray(sol_in.get("lam_g", [])).size == tr.lbg.size:
            multipliers = (np.asarray(sol_in["lam_g"], dtype=float), np.asarray(sol_in["lam_x"], dtype=float))
        tried: list[dict[str, Any]] = []
        best, best_index = None, 0
        for kind, x0 in zip(kinds, x0s):
            if kind == "corridor":
                run = self._corridor_start(problem, built, tr, x0, p, w, n)
            else:
                run = self._ipopt(built, tr, x0, p, w, n, multipliers=multipliers)
            tried.append({"status": run["status"], "iterations": run["iterations"],
                          "objective": run["f"] if run["ok"] else None})
            if run["ok"] and (best is None or run["f"] < best["f"]):
                best, best_index = run, len(tried) - 1
        if best is None and warm:
            # a warm solve that fails (e.g. creeps to max_iter with the barrier held small) gets
            # one cold solve from the same point: the adaptive barrier, no multipliers
            run = self._ipopt(built, tr, x0s[0], p, w, n)
            tried.append({"status": run["status"], "iterations": run["iterations"], "objective": None})
            best = run if run["ok"] else None
        if best is None:
            first = tried[0]
            return SolveResult.failed(f"IPOPT: {first['status']}", status=first["status"],
                                      iterations=sum(t["iterations"] for t in tried))
        run = best
        sol, V, status = run["sol"], run["V"], run["status"]
        # a warm solve counts the failed warm run before its cold retry
        iters = sum(t["iterations"] for t in tried) if warm else run["iterations"]
        parts = tr.unpack(V)
        J = np.asarray(tr.J_function(V, p)).ravel()
        traj, events = build_trajectory(problem.model, tr.fn, parts["X"], parts["U"],
                                        float(parts["T"][0]), float(self.speed),
                                        contact_threshold=self.contact_threshold)
        info = dict(events)
        info["half_cycle_duration"] = float(parts["T"][0])
        info["t_solver"] = float(run["t"])
        info["objective"] = float(run["f"])  # the NLP objective (scalarised, with the solver's terms)
        if warm and len(tried) > 1:
            info["cold_fallback"] = 1.0  # the warm solve failed; this is the cold solve from its point
        elif len(tried) > 1:
            # numbers only, so that a study stores them: the kept start's index in ``starts``,
            # and each start's NLP objective (NaN when it failed) and iterations
            info["start"] = float(best_index)
            for i, t in enumerate(tried):
                info[f"start_{i}_objective"] = float("nan") if t["objective"] is None else float(t["objective"])
                info[f"start_{i}_iterations"] = float(t["iterations"])
        return SolveResult(
            state="COMPLETE", F=J, status=status, iterations=iters, trajectory=traj,
            solution={"V": V, "lam_g": np.asarray(sol["lam_g"]).ravel(),
                      "lam_x": np.asarray(sol["lam_x"]).ravel()},
            info=info,
        )

    def _ipopt(self, built: dict[str, Any], tr: Transcription, x0: np.ndarray, p: np.ndarray, w: np.ndarray,
               n: int, *, multipliers: tuple[np.ndarray, np.ndarray] | None = None,
               box: tuple[np.ndarray, np.ndarray] | None = None) -> dict[str, Any]:
        """One IPOPT run from ``x0`` (warm with ``multipliers``; ``box``: other variable bounds)."""
        x0 = np.array(x0, dtype=float)
        tr.fill_accumulators(x0, p)
        lbx, ubx = (tr.lbx, tr.ubx) if box is None else box
        args: dict[str, Any] = {"x0": x0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": tr.lbg, "ubg": tr.ubg}
        solver = built["cold"]
        if multipliers is not None:
            args["lam_g0"], args["lam_x0"] = multipliers
            solver = self._warm_solver(built)
        if tr.epigraph:
            # start the epigraph variable where its constraints hold
            J = np.asarray(tr.J_function(x0, p)).ravel()
            Jn = (J - p[n : 2 * n]) / p[2 * n :]
            x0[tr.index["t"]] = float(np.max(w * Jn)) + 1e-6
        sol = solver(**args)
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        V = np.asarray(sol["x"]).ravel()
        f = float(np.asarray(sol["f"]).ravel()[0])
        ok = status in _SUCCESS and bool(np.all(np.isfinite(V))) and np.isfinite(f)
        return {"sol": sol, "V": V, "f": f, "ok": ok, "status": status,
                "iterations": int(stats.get("iter_count", 0)), "t": float(stats.get("t_wall_total", 0.0))}

    def _corridor_start(self, problem: Problem, built: dict[str, Any], tr: Transcription, x0: np.ndarray,
                        p: np.ndarray, w: np.ndarray, n: int) -> dict[str, Any]:
        """The ``"corridor"`` start: solve inside the reference corridor, then release (see ``starts``)."""
        from .corridor import corridor_bounds, corridor_box

        bounds = corridor_bounds(problem.model, problem.reference, list(self.corridor_quantities or ()), tr.N,
                                 float(self.corridor_sd))
        held = self._ipopt(built, tr, x0, p, w, n, box=corridor_box(tr, bounds))
        if not held["ok"]:
            return held
        free = self._ipopt(built, tr, held["V"], p, w, n,
                           multipliers=(np.asarray(held["sol"]["lam_g"]).ravel(),
                                        np.asarray(held["sol"]["lam_x"]).ravel()))
        free["iterations"] += held["iterations"]
        free["t"] += held["t"]
        return free
