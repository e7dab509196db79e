"""The stored, optimised reflex designs (data/reflex/, produced by the project's CMA-ES) walk and run.

Issue 5's criteria, checked on a 10 s simulation of each design with its study's settings:
walking 1.3 m/s without falling, the mean speed of each half of the run within 10 % of the
target; the gait figures against broad ranges.  Running: the stored 3.5 m/s design
(shaped from the collocation prediction, then optimised for the study's own fitness) runs
10 s within 10 % of 3.5 m/s with a flight phase in every cycle.  The stages of the earlier
speed curriculum (2.85, 3.0 and 3.2 m/s; a leaning, stiff-legged gait that locks near
3 m/s) are still checked for what they reach, so that they do not regress.
"""

from __future__ import annotations

import numpy as np
import pytest
from paretogait_plugins.solvers.reflex.fitness import Evaluator
from paretogait_plugins.solvers.reflex.record import gait_figures

from paretogait import load_study_file, paths
from paretogait.runner import build_study

ROOT = paths.project_root()
#: design regressions: 10 s simulations of every stored design (a few seconds in all, more under load)
pytestmark = pytest.mark.slow


def simulate_design(study: str, design: str, speed: float | None = None):
    overrides = {"initial": str(ROOT / "data" / "reflex" / design)}
    if speed is not None:
        overrides["speed"] = speed
    built = build_study(load_study_file(ROOT / "studies" / study).with_solver_settings(**overrides))
    solver = built.solver
    model = built.problem.model
    design_ = solver.design(model)
    ev = Evaluator(built.problem, solver.fitness_settings(), design_)
    res = ev.simulate(solver.initial_design(model))
    fig = gait_figures(model, res.time, res.grf_r, res.grf_l, solver.contact_threshold)
    return res, fig, float(solver.speed)


def half_speeds(res) -> tuple[float, float]:
    i = res.coordinate_names.index("pelvis_tx")
    x, t = res.q[:, i], res.time
    h = len(t) // 2
    return (x[h] - x[0]) / (t[h] - t[0]), (x[-1] - x[h]) / (t[-1] - t[h])


@pytest.mark.parametrize("design", ["walking_1.3_shaped.json", "walking_1.3.json"])
def test_stored_walking_design_walks_10_s_at_1_3_m_s(design):
    """The study's design (shaped from the collocation prediction) and the earlier one (curriculum start)."""
    res, fig, v = simulate_design("walking_reflex.toml", design)
    assert res.status == "completed", res.message
    assert res.time_reached == pytest.approx(10.0)
    v1, v2 = half_speeds(res)
    assert abs(v1 - v) <= 0.1 * v and abs(v2 - v) <= 0.1 * v, (v1, v2)
    assert abs(res.mean_speed - v) <= 0.1 * v
    # walking, not running: a double-support gait with no flight, steps of a human duration
    assert fig["n_heel_strikes"] >= 8
    assert fig["flight_fraction"] == 0.0
    assert 0.5 <= fig["stance_fraction"] <= 0.8, fig
    assert 0.8 <= fig["cycle_duration"] <= 1.6, fig
    print(f"\nwalking design {design}: v = {v1:.3f}/{v2:.3f} m/s, {fig}")


def test_shaped_walking_design_flexes_its_knee_more_and_lands_softer():
    """Shaping from the collocation prediction: more knee flexion, lower GRF peak than the plain design."""
    shaped, fs, _ = simulate_design("walking_reflex.toml", "walking_1.3_shaped.json")
    plain, fp, _ = simulate_design("walking_reflex.toml", "walking_1.3.json")

    def knee_flexion_deg(res):
        last = res.time > res.time[-1] - 2.0
        return float(np.degrees(-res.q[last, res.coordinate_names.index("knee_angle_r")]).max())

    assert knee_flexion_deg(shaped) > 20.0 > knee_flexion_deg(plain)  # 25 against 13 deg (Falisse 2019: 66)
    assert fs["peak_vertical_grf_bw"] < fp["peak_vertical_grf_bw"] - 0.5  # 3.3 against 4.4 BW


def test_stored_running_design_runs_10_s_at_3_5_m_s_with_flight_phases():
    """Issue 5's running criterion, on the study's own settings (its initial design is this file)."""
    res, fig, v = simulate_design("running_reflex.toml", "running_3.5.json")
    assert v == 3.5
    assert res.status == "completed", res.message
    assert res.time_reached == pytest.approx(10.0)
    v1, v2 = half_speeds(res)
    assert abs(v1 - v) <= 0.1 * v and abs(v2 - v) <= 0.1 * v, (v1, v2)
    assert fig["n_heel_strikes"] >= 12
    assert fig["flight_in_every_cycle"] == 1.0 and fig["flight_fraction"] > 0.15, fig
    assert fig["stance_fraction"] < 0.45, fig  # human running at 3.5 m/s: about 0.3-0.4
    assert 0.5 <= fig["cycle_duration"] <= 0.9, fig
    # upright, with a knee that flexes in swing (unlike the stiff-legged curriculum stages)
    n = res.coordinate_names
    last = res.time > res.time[-1] - 2.0
    trunk = res.q[last, n.index("pelvis_tilt")] + res.q[last, n.index("lumbar_extension")]
    assert np.degrees(np.abs(trunk)).max() < 35.0
    assert np.degrees(-res.q[last, n.index("knee_angle_r")]).max() > 30.0  # 35 deg (humans: 90+, see docs)
    print(f"\nrunning design: v = {v1:.3f}/{v2:.3f} m/s, {fig}")


@pytest.mark.parametrize("design, speed", [
    ("running_stage_2.85.json", 2.85), ("running_stage_3.0.json", 3.0), ("running_stage_3.2_robust.json", 3.2),
])
def test_stored_running_stage_runs_10_s_at_its_speed_with_flight_in_every_cycle(design, speed):
    res, fig, v = simulate_design("running_reflex.toml", design, speed=speed)
    assert v == speed
    assert res.status == "completed", res.message
    v1, v2 = half_speeds(res)
    assert abs(v1 - v) <= 0.1 * v and abs(v2 - v) <= 0.1 * v, (v1, v2)
    assert fig["n_heel_strikes"] >= 10
    assert fig["flight_in_every_cycle"] == 1.0 and fig["flight_fraction"] > 0.05, fig
    assert fig["stance_fraction"] < 0.5, fig  # running: each foot on the ground less than half the cycle
    print(f"\nrunning stage {speed} m/s: v = {v1:.3f}/{v2:.3f} m/s, {fig}")


def test_a_stage_reused_at_3_5_m_s_keeps_its_initial_velocity():
    """At the study's 3.5 m/s target a stored 3.2 m/s stage keeps its start (init.speed_factor rescaled)."""
    a, _, _ = simulate_design("running_reflex.toml", "running_stage_3.2_robust.json", speed=3.2)
    b, _, v = simulate_design("running_reflex.toml", "running_stage_3.2_robust.json")
    assert v == 3.5
    np.testing.assert_allclose(a.qdot[0], b.qdot[0], atol=1e-12)
    assert b.status == "completed" and b.mean_speed == pytest.approx(a.mean_speed, rel=1e-9)
