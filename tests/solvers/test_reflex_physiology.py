"""Issue 12's reflex criteria on the stored designs of the knee-stop studies (walking and running).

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

`studies/running_reflex_knee_stop.toml` (`data/reflex/running_3.5_knee_stop.json`):
10 s at 3.5 m/s within 10 % with a flight phase in every cycle; swing knee flexion
>= 80 deg; vertical GRF <= 3.5 BW raw; pelvis tilt within 20 deg of Hamner 2013's
4 m/s mean.

What the designs do not do (their shape; docs/physiology.md) is asserted as it stands,
so that a change that makes them more human shows.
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


def _simulate(study: str, design: str):
    """The design's 10 s simulation with its study's settings, its gait figures, the speed and the model."""
    from paretogait.config import load_study_file
    from paretogait.runner import build_study

    res, fig, v = simulate_design(study, design)
    return res, fig, v, build_study(load_study_file(ROOT / "studies" / study)).problem.model


@pytest.fixture(scope="module")
def run():
    return _simulate(STUDY, DESIGN)


@pytest.mark.parametrize("study, design", [(STUDY, DESIGN), ("running_reflex_knee_stop.toml",
                                                               "running_3.5_knee_stop.json")])
def test_the_study_uses_the_knee_stop_and_its_design(study, design):
    from paretogait.config import load_study_file

    spec = load_study_file(ROOT / "studies" / study)
    assert spec.model.params["knee_stop"] == -5.0
    assert spec.solver.params["initial"].endswith(design)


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


RUN_STUDY, RUN_DESIGN = "running_reflex_knee_stop.toml", "running_3.5_knee_stop.json"
HAMNER_4 = ROOT / "data" / "references" / "tidy_hamner2013_4ms.csv"


@pytest.fixture(scope="module")
def running():
    return _simulate(RUN_STUDY, RUN_DESIGN)


def test_it_runs_10_s_at_3_5_m_s_with_flight_in_every_cycle(running):
    res, fig, v, _ = running
    assert v == 3.5 and res.status == "completed", res.message
    v1, v2 = half_speeds(res)
    assert abs(v1 - v) <= 0.1 * v and abs(v2 - v) <= 0.1 * v, (v1, v2)
    assert fig["n_heel_strikes"] >= 12
    assert fig["flight_in_every_cycle"] == 1.0 and fig["flight_fraction"] > 0.15, fig
    assert fig["stance_fraction"] < 0.45 and 0.5 <= fig["cycle_duration"] <= 0.9, fig


def test_issue_12_reflex_running_criteria_hold(running):
    res, _, v, model = running
    g = run_figures(model, res.time, res.q, res.coordinate_names, res.grf_r, res.grf_l)
    tilt = float(np.mean(load_reference(HAMNER_4).get("pelvis_tilt").mean))  # deg
    checks = reflex_criteria(g, running=True, speeds=half_speeds(res), target=v, ref_tilt_mean_deg=tilt)
    assert len(checks) == 4
    failed = [c for c in checks if not c[1]]
    assert not failed, failed


def test_the_running_shape_as_it_stands(running):
    """Against Hamner 4 m/s: a human hip and vertical GRF shape, not yet a human knee and ankle (docs/physiology.md)."""
    res, _, _, model = running
    traj, _ = trajectory_from_simulation(model, res, record_every=1)
    h = human_figures(model, traj, load_reference(HAMNER_4))
    assert h["r2"]["grf_vertical"] >= 0.6  # 0.71
    assert h["r2"]["hip_flexion"] >= 0.7  # 0.80
    assert h["flight_fraction"] > 0.1
    assert h["r2"]["knee_angle"] < 0.7 and h["r2"]["ankle_angle"] < 0.4  # 0.55, -1.39
