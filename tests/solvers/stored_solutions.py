"""Tests of a stored lower-level solution (``data/solutions/``), shared by the modules that assert
issue 12's criteria on a prediction that only a long search or a particular start reaches.

:func:`stored_prediction` builds the study today and re-solves its problem at the stored weights,
warm-started from the file (cached per study and file); :func:`stored_solution_tests` makes the
tests a module assigns to its own names.  Not a test module itself.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from test_gait_physiology import ROOT, walking_criteria_of


@functools.cache
def stored_prediction(study: str, solution: str):
    """The stored solution ``data/solutions/<solution>``, ``study`` built today, and the solve of
    its problem at the solution's weights warm-started from it."""
    from paretogait.config import load_study_file
    from paretogait.runner import build_study
    from paretogait.solution_file import read_solution_file
    from paretogait.testing import shared_data_or_skip

    shared_data_or_skip()
    stored = read_solution_file(ROOT / "data" / "solutions" / solution)
    built = build_study(load_study_file(ROOT / "studies" / study))
    res = built.solver.solve(built.problem, stored.w, normalize=True, warm_start=stored.warm_start())
    return stored, built, res


def stored_solution_tests(study: str, solution: str, eval_id: int, w: list[float], dev: float, *,
                          made_by: str | None = None, criteria_of=walking_criteria_of):
    """Four tests of a study's stored solution: it is evaluation ``eval_id`` of the study
    ``made_by`` (default: ``study``; -1: made by a script, not a study run) at ``w`` with summed
    deviation ``dev``, of today's problem of ``study`` (same anchor token); the warm start returns
    to it (at most 25 iterations, no scaled state or step moved by 0.1 or more, no control by 0.5); a solve
    at a hundred times tighter IPOPT tol lowers its objective by less than 0.5 %; and a
    ``criteria`` fixture of its prediction, ``criteria_of(study, model, result)`` (walking by default, for
    :func:`walking_criterion_tests`).  Assign them to module names (``test_...`` and
    ``criteria``) so that pytest collects them."""

    def test_the_stored_solution_is_the_study_s_best() -> None:
        stored, built, _ = stored_prediction(study, solution)
        assert stored.study == (made_by or study).removesuffix(".toml")
        assert stored.eval_id == eval_id
        np.testing.assert_allclose(stored.w, w)
        assert sum(stored.deviations.values()) == pytest.approx(dev, abs=0.01)
        stored.check_token(built.anchor_token, study)

    def test_the_warm_start_returns_to_the_stored_optimum() -> None:
        stored, built, res = stored_prediction(study, solution)
        assert res.state == "COMPLETE", res.message
        # at tol 1e-6 the warm barrier (mu_init 1e-6) starts at the tolerance itself: returning to a
        # stored optimum takes 10-20 iterations (15 for the knee-stop best); a moved optimum takes more
        assert res.iterations <= 25, f"{res.iterations} iterations: the optimum moved; regenerate {solution}"
        # the scaled states and steps (order one) must stay; the controls only to 0.5: at tol 1e-6 an
        # acceleration of one node can slide along a flat direction (the running start's re-solve moved
        # one scaled acceleration by 0.16 with the objective 0.05 % lower, every state by < 0.02); not
        # the objective accumulators, which follow from them and are as large as the integrals (tens)
        index = built.solver.transcription(built.problem).index
        dV = np.abs(np.asarray(res.solution["V"]) - stored.solution["V"])
        moved = max(float(dV[sl].max()) for name, sl in index.items() if name not in ("Q", "Qm", "U", "Um"))
        assert moved < 0.1, f"the states moved by {moved:.3g}; regenerate {solution}"
        moved_u = max(float(dV[index[name]].max()) for name in ("U", "Um") if name in index)
        assert moved_u < 0.5, f"the controls moved by {moved_u:.3g}; regenerate {solution}"

    def test_the_stored_optimum_is_converged() -> None:
        # IPOPT's tol is relative to the NLP's scaling: a small objective (a weighted sum whose
        # largest terms have weight 0) can meet it far above the optimum.  A hundred times tighter,
        # the solve from the stored point must not find a lower objective by more than 0.5 %.
        stored, built, res = stored_prediction(study, solution)
        tight = type(built.solver)(**{**built.solver.get_params(), "tol": built.solver.tol / 100})
        again = tight.solve(built.problem, stored.w, normalize=True, warm_start=stored.warm_start())
        assert again.state == "COMPLETE", again.message
        f, f_tight = float(res.info["objective"]), float(again.info["objective"])
        assert f_tight > f - 0.005 * abs(f), (
            f"at tol {tight.tol:g} the objective falls from {f:.6g} to {f_tight:.6g}: the stored solution "
            f"is not converged; regenerate {solution} with a tighter [solver] tol")

    @pytest.fixture(scope="module")
    def criteria() -> dict[str, tuple[bool, str]]:
        _, built, res = stored_prediction(study, solution)
        return criteria_of(study, built.model, res)

    return (test_the_stored_solution_is_the_study_s_best, test_the_warm_start_returns_to_the_stored_optimum,
            test_the_stored_optimum_is_converged, criteria)

