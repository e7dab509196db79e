"""Every model folder under data/models/ is registered, loaded and stepped.

A folder ``data/models/<name>/`` must hold a ``README.md`` and a parameter
file, and an entry point ``<name>`` in the ``paretogait.models`` group must
load it.  The test builds each view the model declares and steps it: the
CasADi view's implicit dynamics at a neutral state, and 200 MuJoCo steps.
"""

from __future__ import annotations

from importlib.metadata import entry_points

import numpy as np
import pytest

from paretogait.paths import models_dir

MODEL_DIRS = sorted(p for p in models_dir().iterdir() if p.is_dir()) if models_dir().is_dir() else []


def _entry_point(name: str):
    for ep in entry_points(group="paretogait.models"):
        if ep.name == name:
            return ep
    return None


def test_there_is_at_least_one_model() -> None:
    assert MODEL_DIRS, f"no model folders under {models_dir()}"


@pytest.mark.parametrize("folder", MODEL_DIRS, ids=[p.name for p in MODEL_DIRS])
def test_model_folder_loads_and_steps(folder) -> None:
    assert (folder / "README.md").is_file(), f"{folder} has no README.md stating its sources"
    data_files = [p for p in folder.iterdir() if p.suffix in (".toml", ".json", ".yaml", ".yml")]
    assert data_files, f"{folder} has no parameter file"
    ep = _entry_point(folder.name)
    assert ep is not None, f"no entry point {folder.name!r} in the paretogait.models group"
    _load_and_step(ep.load()())


#: gait2d's variants chosen in a study's [model] table (issue 11, item 4)
VARIANTS = {"toes": {"toes": True}, "compliant": {"tendons": "compliant"},
            "toes-compliant": {"toes": True, "tendons": "compliant"},
            "falisse2019": {"contact": "falisse2019"},
            "compliant-falisse2019": {"tendons": "compliant", "contact": "falisse2019"},
            "toes-compliant-falisse2019-stiff": {"toes": True, "tendons": "compliant", "contact": "falisse2019_stiff"},
            "sole-4": {"foot_flat_angle": -4.0}, "knee-stop-5": {"knee_stop": -5.0},
            "compliant-falisse2019-sole-4": {"tendons": "compliant", "contact": "falisse2019", "foot_flat_angle": -4.0}}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_gait2d_variant_loads_and_steps(variant) -> None:
    _load_and_step(_entry_point("gait2d").load()(**VARIANTS[variant]))


def _load_and_step(model) -> None:
    signals = model.signals()
    assert "q" in signals and "qdot" in signals

    if "casadi" in model.capabilities:
        view = model.casadi_view()
        f = view.dynamics_residual
        args = [np.zeros(f.size_in(i)) for i in range(f.n_in())]
        res = np.asarray(f(*args))
        assert np.all(np.isfinite(res))
    if "mujoco" in model.capabilities:
        import mujoco

        from paretogait.testing.conformance import check_contract

        check_contract(model)
        lay = model.layout()
        fv = model.forward_view()
        sim = fv.simulator()
        q0 = np.zeros(lay.nq)
        q0[lay.index(lay.base.vertical)] = 1.0
        sim.reset(q0)
        e = np.full(lay.nm, 0.05)
        for _ in range(200):
            sim.step(e, np.zeros(fv.model.nu))
        assert np.all(np.isfinite(sim.data.qpos)) and np.all(np.isfinite(sim.a))
        assert sim.data.time == pytest.approx(200 * fv.model.opt.timestep)
        mujoco.mj_forward(fv.model, sim.data)
