"""Predicted running against human running (issue 12, collocation running criteria).

Solves ``studies/running_collocation.toml`` (equal weights, Chebyshev) with the
fixed anchors of ``test_gait_physiology.py`` and checks the issue-12 running
criteria against Hamner & Delp 2013 at 4 m/s (``paretogait.physiology``):
flight, swing knee flexion >= 90 deg, an active vertical-GRF peak of
2.2-3.0 BW in mid-stance above any impact peak, and a half cycle that is not
at a duration bound.

The criteria that do not hold yet are strict ``xfail`` tests with the values
measured on 2026-12-15 (docs/physiology.md, "Collocation running"): they fail
as soon as a change makes them hold, so that the marker is removed then (one
that lies within a sample of its threshold is non-strict: ``CASES``).

The same criteria for ``studies/running_toes_compliant_falisse_sole.toml`` (toes,
compliant tendons, the Falisse 2019 foot, the sole level at -4 deg), solved with
that study's own anchors (``TCFS_UTOPIA``/``TCFS_NADIR``, from its run of
2026-12-22: ``paretogait study run studies/running_toes_compliant_falisse_sole.toml``),
so the solve is the study's own prediction: its half cycle is off the duration
bound (compliant tendons, docs/physiology.md "The model leads and the sole in
running"); its single peak (2.66 BW) comes at 7 % of the cycle, before mid-stance.
Slow: one solve each (one to two minutes on one core).
"""

from __future__ import annotations

import pytest
from test_gait_physiology import ROOT, RUN_NADIR, RUN_UTOPIA, criterion_marks, solve_study

pytestmark = pytest.mark.slow


#: anchors of studies/running_toes_compliant_falisse_sole.toml (its run of 2026-12-22, the file's
#: normalization/utopia and /nadir)
TCFS_UTOPIA = [5.061833108625957e-13, 2.8908548128605263e-08, 15.145860038713003, 10941.739230595558]
TCFS_NADIR = [0.08141514234883673, 0.3122441097643146, 543.9089113201211, 165817.7979268857]


def running_criteria_of(study: str, model, res) -> dict[str, tuple[bool, str]]:
    """Issue 12's running criteria of a solve of ``study`` against Hamner 2013 at 4 m/s:
    ``{criterion: (ok, value)}`` (the duration bounds are the study's)."""
    from paretogait.config import load_study_file
    from paretogait.physiology import human_figures, running_criteria
    from paretogait.reference import load_reference
    from paretogait.testing import shared_data_or_skip

    data = shared_data_or_skip()
    assert res.state == "COMPLETE", res.message
    g = human_figures(model, res.trajectory, load_reference(data / "hamner2013" / "tidy_hamner2013_4ms.csv"))
    lo, hi = load_study_file(ROOT / "studies" / study).solver.params["duration"]
    return {what: (ok, value) for what, ok, value in running_criteria(
        g, half_cycle=float(res.info["half_cycle_duration"]), duration_bounds=(lo, hi))}


#: the five running criteria, in the order of ``paretogait.physiology.running_criteria``
RUNNING_CRITERIA = [
    "flight phase", "swing knee flexion >= 90 deg", "active GRF peak 2.2-3.0 BW in mid-stance",
    "any impact peak lower than the active peak", "half cycle not at a duration bound",
]


def running_criterion_tests(missed: dict[str, str] | None = None):
    """The two tests of a module with a ``criteria`` fixture of a running prediction that meets
    the five criteria but those of ``missed`` (criterion -> the measured value: a strict xfail
    unless it starts with "~"): they are listed in order, and each holds.  Assign both to module
    names starting with ``test_`` so that pytest collects them."""
    missed = dict(missed or {})
    unknown = set(missed) - set(RUNNING_CRITERIA)
    assert not unknown, f"not running criteria: {sorted(unknown)}"

    def test_every_running_criterion_is_listed(criteria) -> None:
        assert list(criteria) == RUNNING_CRITERIA

    @pytest.mark.parametrize("criterion", [
        pytest.param(c, id=c, marks=criterion_marks(missed.get(c))) for c in RUNNING_CRITERIA])
    def test_running_criterion(criterion: str, criteria) -> None:
        ok, value = criteria[criterion]
        assert ok, f"{criterion}: {value}"

    return test_every_running_criterion_is_listed, test_running_criterion


def _criteria(study: str, utopia: list[float], nadir: list[float]) -> dict[str, tuple[bool, str]]:
    """Running criteria of the study's prediction against Hamner 2013 at 4 m/s."""
    model, res = solve_study(study, utopia, nadir)
    return running_criteria_of(study, model, res)


@pytest.fixture(scope="module")
def running():
    """Figures and criteria of the running study's prediction."""
    return _criteria("running_collocation.toml", RUN_UTOPIA, RUN_NADIR)


@pytest.fixture(scope="module")
def running_tcfs():
    """The same for the toes + compliant + Falisse-foot + sole study, with its own anchors."""
    return _criteria("running_toes_compliant_falisse_sole.toml", TCFS_UTOPIA, TCFS_NADIR)


#: (fixture, criterion, None when it holds / the measured value when it does not: a strict xfail;
#: "~" before the value: a non-strict xfail, where the value lies within a sample of the threshold and
#: the optimum IPOPT reaches depends on the CPU, docs/physiology.md)
CASES = [
    ("running", "flight phase", None),
    ("running", "any impact peak lower than the active peak", None),
    ("running", "swing knee flexion >= 90 deg", "swing knee flexion 60.8 deg (humans ~105 deg)"),
    ("running", "active GRF peak 2.2-3.0 BW in mid-stance", "one 3.27 BW peak at 5 % of the cycle (an impact)"),
    ("running", "half cycle not at a duration bound", "half cycle 0.250 s at its lower bound 0.25 s"),
    ("running_tcfs", "flight phase", None),
    ("running_tcfs", "any impact peak lower than the active peak", None),
    # compliant tendons: 0.278 s (bounds 0.25-0.45); every rigid-tendon row sits at 0.250-0.252 s
    ("running_tcfs", "half cycle not at a duration bound", None),
    ("running_tcfs", "swing knee flexion >= 90 deg", "swing knee flexion 75.5 deg (humans ~105 deg)"),
    ("running_tcfs", "active GRF peak 2.2-3.0 BW in mid-stance",
     "~one 2.66 BW peak at 7 % of the cycle, 21 % of stance (mid-stance from 25 %, i.e. 8.2 % of the cycle)"),
]


@pytest.mark.parametrize("fixture, criterion", [
    pytest.param(f, c, id=f"{f}: {c}", marks=criterion_marks(r)) for f, c, r in CASES])
def test_running_criterion(fixture: str, criterion: str, request) -> None:
    ok, value = request.getfixturevalue(fixture)[criterion]
    assert ok, f"{criterion}: {value}"
