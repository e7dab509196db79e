"""Predicted walking and running look like human gait (issue 4, "what must hold").

One N = 50 solve each, with the solver settings, model, objectives and
reference of ``studies/walking_collocation.toml`` and
``studies/running_collocation.toml`` (equal weights, weighted Chebyshev).
About 40-50 s each on one core.

Normalisation: to keep each test at one solve, utopia and nadir are fixed to
those of a full run of the walking study (4 anchor solves; 2026-12-13, with
the contact stiffness and regularisation of that day).  They are constants
that define the test problem; the running test uses the same ones (a
running study would compute its own anchors).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from paretogait import registry
from paretogait.interfaces import Normalization, Problem
from paretogait_plugins.solvers.collocation.physiology import (
    gait_figures,
    running_checks,
    walking_checks,
)

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
OBJECTIVES = ["soft_max_activation", "arm_activation", "activation_rate", "metabolic_rate"]
#: anchors of a run of studies/walking_collocation.toml (see the module docstring)
UTOPIA = [7.388018158523107e-36, 4.5517491195931636e-09, 1.6617771079413058e-07,
          648.2818180185701]
NADIR = [1.4625180878993111, 0.42542760027489196, 1022.5751562476419, 209808.3654611995]


def solve_study(study: str, token: str):
    """Model and result of the study's solver on its first weight vector."""
    from paretogait.reference import load_reference
    from paretogait.testing import shared_data_or_skip

    cfg = tomllib.loads((ROOT / "studies" / study).read_text())
    ref_path = cfg["reference"]["path"].replace("{shared_data}", str(shared_data_or_skip()))
    model = registry.create("models", cfg["model"]["name"],
                            {k: v for k, v in cfg["model"].items() if k != "name"})
    objs = [registry.create("objectives", o["name"], {}) for o in cfg["objectives"]]
    assert [o["name"] for o in cfg["objectives"]] == OBJECTIVES
    for o in objs:
        o.check_model(model)
    scal = registry.create("scalarizations", cfg["scalarization"]["name"], {})
    problem = Problem(model, objs, scal, Normalization(np.array(UTOPIA), np.array(NADIR)),
                      token=token, reference=load_reference(Path(ref_path)))
    settings = {k: v for k, v in cfg["solver"].items() if k != "name"}
    solver = registry.create("solvers", cfg["solver"]["name"], settings)
    w = np.asarray(cfg["search"]["weights"][0], dtype=float)
    return model, solver.solve(problem, w, normalize=True)


def _assert_all(checks) -> None:
    failed = [f"{what}: {value}" for what, ok, value in checks if not ok]
    assert not failed, "; ".join(failed)


def test_predicted_walking_looks_like_walking() -> None:
    model, res = solve_study("walking_collocation.toml", "physiology-walk")
    assert res.state == "COMPLETE", res.message
    _assert_all(walking_checks(gait_figures(model, res.trajectory)))


def test_predicted_running_has_flight_and_one_grf_peak() -> None:
    model, res = solve_study("running_collocation.toml", "physiology-run")
    assert res.state == "COMPLETE", res.message
    _assert_all(running_checks(gait_figures(model, res.trajectory)))
