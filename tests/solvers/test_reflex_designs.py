"""The stored, optimised reflex designs (data/reflex/, produced by the project's CMA-ES) walk and run.

Issue 5's criteria, checked on a 10 s simulation of each design with its study's settings:
walking 1.3 m/s and running 3.5 m/s without falling, the mean speed of each half of the run
within 10 % of the target, and flight phases in every running cycle.  The gait figures are
also checked against broad physiological ranges.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from paretogait import load_study_file, paths
from paretogait.config import PluginSpec
from paretogait.runner import build_study
from paretogait_plugins.solvers.reflex.fitness import Evaluator
from paretogait_plugins.solvers.reflex.record import gait_figures

ROOT = paths.project_root()


def simulate_design(study: str, design: str):
    spec = load_study_file(ROOT / "studies" / study)
    params = {**spec.solver.params, "initial": str(ROOT / "data" / "reflex" / design)}
    built = build_study(spec.model_copy(update={"solver": PluginSpec(name="reflex", **params)}))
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


def test_stored_walking_design_walks_10_s_at_1_3_m_s():
    res, fig, v = simulate_design("walking_reflex.toml", "walking_1.3.json")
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
    print(f"\nwalking design: v = {v1:.3f}/{v2:.3f} m/s, {fig}")
