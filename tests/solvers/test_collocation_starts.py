"""The collocation multi-start (``[solver] starts``): every start solved, the lowest NLP objective kept.

Slow: a coarse (N = 25) walking problem, three to four solves.
"""

from __future__ import annotations

import numpy as np
import pytest
from paretogait_plugins.solvers.collocation import Collocation

from paretogait import registry
from paretogait.config import validate_plugin_params
from paretogait.errors import ConfigError, InputError
from paretogait.interfaces import Normalization, Problem

pytestmark = pytest.mark.slow

SETTINGS = {"speed": 1.2, "mesh_intervals": 25, "duration": [0.4, 0.7], "guess": "reference"}


def _problem(reference, token: str) -> Problem:
    model = registry.create("models", "gait2d", {"body_mass": 62.0, "height": 1.70})
    objs = [registry.create("objectives", n, {}) for n in ("muscle_effort", "activation_rate")]
    return Problem(model, objs, registry.create("scalarizations", "weighted_sum", {}),
                   Normalization.identity(len(objs)), token=token, reference=reference)


@pytest.fixture(scope="module")
def falisse():
    from paretogait.reference import load_reference
    from paretogait.testing import shared_data_or_skip

    return load_reference(shared_data_or_skip() / "falisse2019" / "tidy_falisse2019.csv")


@pytest.fixture(scope="module")
def solves(falisse):
    problem = _problem(falisse, "test-starts")
    single = registry.create("solvers", "collocation", SETTINGS).solve(problem, [0.5, 0.5], normalize=False)
    multi_solver = registry.create("solvers", "collocation", {
        **SETTINGS, "starts": ["reference", "corridor"], "corridor_quantities": ["knee_angle"],
        "corridor_sd": 0.5})
    multi = multi_solver.solve(problem, [0.5, 0.5], normalize=False)
    return single, multi


def test_every_start_is_solved_and_the_lowest_objective_is_kept(solves) -> None:
    single, multi = solves
    assert single.state == multi.state == "COMPLETE"
    info = multi.info
    objective = [info["start_0_objective"], info["start_1_objective"]]
    assert "start_2_objective" not in info
    done = [i for i, f in enumerate(objective) if np.isfinite(f)]
    assert done, objective
    best = min(done, key=lambda i: objective[i])
    assert info["start"] == best
    assert info["objective"] == pytest.approx(objective[best], rel=1e-12)
    # the first start is the single-start solve (the same NLP, the same guess): the multi-start is never worse
    assert objective[0] == pytest.approx(single.info["objective"], rel=1e-9)
    assert info["objective"] <= single.info["objective"] * (1 + 1e-12)
    # the corridor start counts both of its solves (held, then released)
    assert info["start_1_iterations"] > 0
    assert "start" not in single.info


def test_a_multi_start_result_can_be_stored(solves) -> None:
    from paretogait.storage import _check_info

    _, multi = solves
    stored = _check_info(multi.info)  # what a study writes; raises on a value that is not a number
    assert stored["start"] == multi.info["start"]


def test_a_corridor_start_needs_its_quantities_and_the_reference() -> None:
    with pytest.raises(ConfigError, match="corridor_quantities"):
        validate_plugin_params(Collocation, {"starts": ["reference", "corridor"]}, where="solver")
    with pytest.raises(ConfigError, match="starts"):
        validate_plugin_params(Collocation, {"starts": ["reference", "tracking"]}, where="solver")
    solver = registry.create("solvers", "collocation", {
        **SETTINGS, "guess": "standing", "starts": ["corridor"], "corridor_quantities": ["knee_angle"]})
    with pytest.raises(InputError, match="reference"):
        solver.solve(_problem(None, "test-starts-noref"), [0.5, 0.5], normalize=False)
