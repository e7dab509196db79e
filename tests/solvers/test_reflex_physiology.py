"""Issue 12's reflex-walking criteria on the stored design of the knee-stop study.

`studies/walking_reflex_knee_stop.toml` (gait2d with the knee stop at 5 deg flexion,
`[model] knee_stop = -5`) starts from `data/reflex/walking_1.3_knee_stop.json`, trained
with the criteria terms and a tracking stage (its provenance and docs/physiology.md,
"Reflex walking with the knee stop", give the commands).  A 10 s simulation with the
study's settings, raw 2 ms samples after the first second (as
`tests/benchmarks/check_gait_physiology.py`):

* 10 s at 1.3 m/s within 10 % in both halves, a walk (>= 8 heel strikes, no flight in
  the debounced contact, stance 0.5-0.8 of a 0.8-1.6 s cycle: the stored designs' test);
* swing knee flexion >= 45 deg (here: after toe-off, not the stance's largest flexion);
* vertical GRF peaks <= 1.6 BW; knee never past +5 deg.

What the design does not do (its shape; docs/physiology.md) is asserted as it stands,
so that a change that makes it more human shows.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from paretogait_plugins.solvers.reflex.record import trajectory_from_simulation
from test_reflex_designs import half_speeds, simulate_design

from paretogait import paths
from paretogait.physiology import human_figures, reflex_criteria, run_figures
from paretogait.reference import load_reference

ROOT = paths.project_root()
pytestmark = pytest.mark.slow  # one 10 s simulation (about a second)

STUDY, DESIGN = "walking_reflex_knee_stop.toml", "walking_1.3_knee_stop.json"


@pytest.fixture(scope="module")
def run():
    res, fig, v = simulate_design(STUDY, DESIGN)
    from paretogait.config import load_study_file
    from paretogait.runner import build_study

    model = build_study(load_study_file(ROOT / "studies" / STUDY)).problem.model
    return res, fig, v, model


def test_the_study_uses_the_knee_stop_and_its_design():
    from paretogait.config import load_study_file

    spec = load_study_file(ROOT / "studies" / STUDY)
    assert spec.model.params["knee_stop"] == -5.0
    assert spec.solver.params["initial"].endswith(DESIGN)


def test_it_walks_10_s_at_1_3_m_s(run):
    res, fig, v, _ = run
    assert res.status == "completed", res.message
    v1, v2 = half_speeds(res)
    assert abs(v1 - v) <= 0.1 * v and abs(v2 - v) <= 0.1 * v, (v1, v2)
    assert fig["n_heel_strikes"] >= 8
    assert fig["flight_fraction"] == 0.0
    assert 0.5 <= fig["stance_fraction"] <= 0.8, fig
    assert 0.8 <= fig["cycle_duration"] <= 1.6, fig


def test_issue_12_reflex_walking_criteria_hold(run):
    res, _, v, model = run
    g = run_figures(model, res.time, res.q, res.coordinate_names, res.grf_r, res.grf_l)
    checks = reflex_criteria(g, running=False, speeds=half_speeds(res), target=v)
    assert len(checks) == 4
    failed = [c for c in checks if not c[1]]
    assert not failed, failed


def test_the_largest_knee_flexion_is_in_swing(run):
    """Every stride after the first second flexes the knee >= 45 deg while its foot is off the ground."""
    from paretogait_plugins.solvers.reflex.record import contact_mask, heel_strikes

    res, _, _, _ = run
    t, fy = res.time, res.grf_r[:, 1]
    on = contact_mask(t, fy, 20.0)
    hs = np.searchsorted(t, heel_strikes(t, fy, 20.0, on=on))
    flex = -np.degrees(res.q[:, res.coordinate_names.index("knee_angle_r")])
    swings = [flex[a:b][~on[a:b]].max() for a, b in itertools.pairwise(hs) if t[a] >= 1.0]
    assert len(swings) >= 7
    assert min(swings) >= 45.0, swings


def test_its_shape_as_it_stands(run):
    """The last cycle against Falisse 2019 (docs/physiology.md): a human hip, not yet a human knee or ankle."""
    res, _, _, model = run
    traj, _ = trajectory_from_simulation(model, res, record_every=1)
    h = human_figures(model, traj, load_reference(ROOT / "data" / "references" / "tidy_falisse2019.csv"))
    assert h["r2"]["hip_flexion"] >= 0.8
    assert h["r2"]["knee_angle"] < 0.7 and h["r2"]["ankle_angle"] < 0.4  # criteria of the collocation group: not met
