"""Predicted running against human running (issue 12, collocation running criteria).

Solves ``studies/running_collocation.toml`` (equal weights, Chebyshev) with the
fixed anchors of ``test_gait_physiology.py`` and checks the issue-12 running
criteria against Hamner & Delp 2013 at 4 m/s (``paretogait.physiology``):
flight, swing knee flexion >= 90 deg, an active vertical-GRF peak of
2.2-3.0 BW in mid-stance above any impact peak, and a half cycle that is not
at a duration bound.

The criteria that do not hold yet are strict ``xfail`` tests with the values
measured on 2026-12-15 (docs/physiology.md, "Collocation running"): they fail
as soon as a change makes them hold, so that the marker is removed then.
Slow: one solve (about a minute on one core).
"""

from __future__ import annotations

import pytest
from test_gait_physiology import ROOT, RUN_NADIR, RUN_UTOPIA, solve_study

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def running():
    """Figures and criteria of the running study's prediction."""
    from paretogait.config import load_study_file
    from paretogait.physiology import human_figures, running_criteria
    from paretogait.reference import load_reference
    from paretogait.testing import shared_data_or_skip

    data = shared_data_or_skip()
    model, res = solve_study("running_collocation.toml", RUN_UTOPIA, RUN_NADIR)
    assert res.state == "COMPLETE", res.message
    g = human_figures(model, res.trajectory, load_reference(data / "hamner2013" / "tidy_hamner2013_4ms.csv"))
    lo, hi = load_study_file(ROOT / "studies" / "running_collocation.toml").solver.params["duration"]
    return {what: (ok, value) for what, ok, value in running_criteria(
        g, half_cycle=float(res.info["half_cycle_duration"]), duration_bounds=(lo, hi))}


def _holds(crit, what: str) -> None:
    ok, value = crit[what]
    assert ok, f"{what}: {value}"


def test_predicted_running_has_flight(running) -> None:
    _holds(running, "flight phase")


def test_any_impact_peak_is_below_the_largest_peak(running) -> None:
    _holds(running, "any impact peak lower than the active peak")


@pytest.mark.xfail(strict=True, reason="swing knee flexion 60.8 deg (humans ~105 deg); docs/physiology.md")
def test_swing_knee_flexion_is_human(running) -> None:
    _holds(running, "swing knee flexion >= 90 deg")


@pytest.mark.xfail(strict=True, reason="one 3.13 BW peak at 6 % of the cycle (an impact); docs/physiology.md")
def test_active_grf_peak_in_mid_stance(running) -> None:
    _holds(running, "active GRF peak 2.2-3.0 BW in mid-stance")


@pytest.mark.xfail(strict=True, reason="half cycle 0.250 s at its lower bound 0.25 s; docs/physiology.md")
def test_half_cycle_is_not_at_a_duration_bound(running) -> None:
    _holds(running, "half cycle not at a duration bound")
