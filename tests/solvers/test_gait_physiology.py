"""Predicted walking and running look like human gait (issue 4, "what must hold").

One N = 50 solve each, with the solver settings, model, objectives and
reference of ``studies/walking_collocation.toml`` and
``studies/running_collocation.toml`` (equal weights, weighted Chebyshev).
About 40-50 s each on one core.

Normalisation: to keep each test at one solve, utopia and nadir are fixed to
those of a full run of the walking study with the current model and settings
(`paretogait study run studies/walking_collocation.toml`, 4 anchor solves,
2026-12-13, after the contact stiffness and regularisation changes; that
run's own equal-weight solve gave stance 55.2 %, peaks 2.18 / 0.99 BW, knee
65 deg, 1.45 cm), and of the running study likewise (`paretogait study run
studies/running_collocation.toml`, 2026-12-13, 4 anchors in 26 min on 2
cores; its equal-weight solve: flight 33 %, one peak of 3.13 BW).  They are
constants that define each test problem.

Issue 12 (human-like gait, docs/physiology.md): the same walking problem
with the GRF-excess penalty (``grf_penalty = 10`` above 1.4 BW, SCONE's
threshold), at the same fixed anchors, meets the issue-12 criteria in
``MET_WITH_PENALTY``; the study itself does not use the penalty (with anchors
of its own, solved with the penalty, the equal-weight optimum crouches:
docs/physiology.md).  Every criterion is printed by
``tests/benchmarks/check_gait_physiology.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from paretogait_plugins.solvers.collocation.physiology import (
    gait_figures,
    running_checks,
    walking_checks,
)

from paretogait.physiology import human_figures, walking_criteria

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
OBJECTIVES = ["soft_max_activation", "arm_activation", "activation_rate", "metabolic_rate"]
#: anchors of a run of studies/walking_collocation.toml (see the module docstring)
UTOPIA = [5.896937284401445e-39, 4.313285476300993e-11, 0.0017740907058789346, 969.6651006837862]
NADIR = [8.845565707155201e-10, 0.03008142240591939, 39.542817195262295, 228408.8588747538]
#: anchors of a run of studies/running_collocation.toml (see the module docstring)
RUN_UTOPIA = [1.7581840391677983e-13, 1.739594738645186e-08, 8.885910108124431, 5676.631263946421]
RUN_NADIR = [0.013855070758506406, 0.3457655034004742, 505.92763016514584, 178750.39771996657]
#: issue-12 walking criteria (paretogait.physiology.walking_criteria) met with the GRF-excess penalty
MET_WITH_PENALTY = [
    "R^2 hip >= 0.7",
    "first hump at 8-25 % of the cycle",
    "no vertical GRF above 1.5 BW",
    "R^2 vertical GRF >= 0.6",
    "swing knee flexion 55-75 deg",
    "stance 58-64 % of the cycle",
]


def reference_of(study: str):
    """The study's reference data (its ``[reference] path``)."""
    from paretogait.config import load_study_file
    from paretogait.reference import load_reference
    from paretogait.testing import shared_data_or_skip

    shared_data_or_skip()
    spec = load_study_file(ROOT / "studies" / study)
    return load_reference(spec.resolve(spec.reference.path))


def solve_study(study: str, utopia: list[float] | None = None, nadir: list[float] | None = None,
                **solver: object):
    """Model and result of the study's solver on its first weight vector, normalised by utopia/nadir.

    Without ``utopia``/``nadir`` the study's own normalisation is used, which must then be one
    that needs no anchor solves (``kind = "fixed"`` or ``"none"``); with them, the study must have
    the four seed objectives those anchors belong to.
    ``solver``: settings that replace the study's ``[solver]`` ones.
    """
    from paretogait.config import NormalizationSection, load_study_file
    from paretogait.runner import build_study
    from paretogait.testing import shared_data_or_skip

    shared_data_or_skip()
    spec = load_study_file(ROOT / "studies" / study)
    if solver:
        spec = spec.with_solver_settings(**solver)
    if utopia is None or nadir is None:
        assert utopia is None and nadir is None, "utopia and nadir go together"
        assert spec.normalization.kind in ("fixed", "none"), spec.normalization.kind
    else:
        assert [o.name for o in spec.objectives] == OBJECTIVES
        norm = NormalizationSection(kind="fixed", utopia=list(utopia), nadir=list(nadir))
        spec = spec.model_copy(update={"normalization": norm})
    built = build_study(spec)
    built.search.start(built.n_obj, spec.study.seed)
    w = np.asarray(built.search.ask()[0], dtype=float)
    return built.model, built.solver.solve(built.problem, w, normalize=True)


def walking_criteria_of(study: str, model, res) -> dict[str, tuple[bool, str]]:
    """Issue 12's walking criteria of a solve of ``study``, against the study's reference: ``{criterion: (ok, value)}``."""
    assert res.state == "COMPLETE", res.message
    g = human_figures(model, res.trajectory, reference_of(study))
    return {what: (ok, value) for what, ok, value in walking_criteria(g)}


def criterion_marks(reason: str | None) -> list:
    """The marks of one criterion case: none when it holds (``reason`` None); else an xfail with the
    measured value, strict unless ``reason`` starts with "~" (near its threshold, or it depends on the
    optimum IPOPT reaches)."""
    if not reason:
        return []
    return [pytest.mark.xfail(strict=not reason.startswith("~"), reason=f"{reason.lstrip('~')}; docs/physiology.md")]


#: the 15 walking criteria, in the order of ``paretogait.physiology.walking_criteria``
WALKING_CRITERIA = [
    "R^2 hip >= 0.7", "R^2 knee >= 0.7", "R^2 ankle >= 0.4", "dev_ja <= 3.5",
    "vertical GRF: two humps of 0.95-1.35 BW", "first hump at 8-25 % of the cycle",
    "no vertical GRF above 1.5 BW", "R^2 vertical GRF >= 0.6", "dev_grf <= 3.5",
    "knee flexes >= 8 deg in loading response", "knee never past 0 deg", "swing knee flexion 55-75 deg",
    "stance 58-64 % of the cycle", "knee moment extensor in early stance, corr >= 0.6", "dev_tq <= 3.5",
]


def walking_cases(missed: dict[str, str]) -> list[tuple[str, str | None]]:
    """The ``(criterion, reason)`` cases of a prediction that meets every walking criterion but
    those of ``missed`` (criterion -> the measured value, a strict xfail unless it starts with "~")."""
    unknown = set(missed) - set(WALKING_CRITERIA)
    assert not unknown, f"not walking criteria: {sorted(unknown)}"
    return [(c, missed.get(c)) for c in WALKING_CRITERIA]


def walking_criterion_tests(cases: list[tuple[str, str | None]]):
    """The two tests of a study's ``(criterion, reason)`` cases, for a module with a ``criteria`` fixture.

    ``test_every_walking_criterion_is_listed`` checks that the cases name every walking criterion
    in order; ``test_walking_criterion`` asserts each one, marked by :func:`criterion_marks`.
    Assign both to module names starting with ``test_`` so that pytest collects them.
    """
    def test_every_walking_criterion_is_listed(criteria) -> None:
        assert [c for c, _ in cases] == list(criteria)

    @pytest.mark.parametrize("criterion", [pytest.param(c, id=c, marks=criterion_marks(r)) for c, r in cases])
    def test_walking_criterion(criterion: str, criteria) -> None:
        ok, value = criteria[criterion]
        assert ok, f"{criterion}: {value}"

    return test_every_walking_criterion_is_listed, test_walking_criterion


def _assert_all(checks) -> None:
    failed = [f"{what}: {value}" for what, ok, value in checks if not ok]
    assert not failed, "; ".join(failed)


def test_predicted_walking_looks_like_walking() -> None:
    model, res = solve_study("walking_collocation.toml", UTOPIA, NADIR)
    assert res.state == "COMPLETE", res.message
    _assert_all(walking_checks(gait_figures(model, res.trajectory)))


def test_the_grf_penalty_removes_the_heel_strike_spike() -> None:
    """The walking problem with the GRF-excess penalty: no spike, stance 58-64 % (docs/physiology.md, pen10)."""
    model, res = solve_study("walking_collocation.toml", UTOPIA, NADIR, grf_penalty=10.0, grf_limit=1.4)
    assert res.state == "COMPLETE", res.message
    _assert_all(walking_checks(gait_figures(model, res.trajectory)))
    human = walking_criteria(human_figures(model, res.trajectory, reference_of("walking_collocation.toml")))
    assert {c[0] for c in human} >= set(MET_WITH_PENALTY)
    _assert_all([c for c in human if c[0] in MET_WITH_PENALTY])


@pytest.fixture(scope="module")
def running_default():
    """Model and result of the default running study (equal weights, the fixed anchors)."""
    model, res = solve_study("running_collocation.toml", RUN_UTOPIA, RUN_NADIR)
    assert res.state == "COMPLETE", res.message
    return model, res


def test_predicted_running_has_flight_and_one_grf_peak(running_default) -> None:
    model, res = running_default
    g = gait_figures(model, res.trajectory)
    checks = running_checks(g)
    _assert_all([c for c in checks if c[0] == "flight phase"])
    assert len(g["peaks_bw"]) == 1 and g["peaks_bw"][0] >= 2.0, g["peaks_bw"]


@pytest.mark.xfail(strict=True, reason="the single vertical-GRF peak of the default running optimum is "
                   "3.27 BW (an impact at 5 % of the cycle) solved to IPOPT's tol 1e-6; the 3.13 BW "
                   "measured at tol 1e-4 was a point 6 % above that optimum (docs/collocation.md, "
                   "\"Tolerance\")")
def test_predicted_running_grf_peak_at_most_3_2_bw(running_default) -> None:
    model, res = running_default
    g = gait_figures(model, res.trajectory)
    assert g["peaks_bw"][0] <= 3.2, g["peaks_bw"]
