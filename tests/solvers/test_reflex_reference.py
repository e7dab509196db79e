"""Gait references for shaping a reflex design: heel-strike base state, mirrored cycle, tracking term."""

from __future__ import annotations

import json
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
from paretogait_plugins.objectives.metabolic_rate import MetabolicRate
from paretogait_plugins.objectives.torque_effort import TorqueEffort
from paretogait_plugins.scalarizations.weighted_sum import WeightedSum
from paretogait_plugins.solvers.reflex.design import ReflexDesign
from paretogait_plugins.solvers.reflex.fitness import (
    TRACK_CAP,
    Evaluator,
    FitnessSettings,
    tracking_error,
)
from paretogait_plugins.solvers.reflex.reference import (
    load_reference,
    reference_from_trajectory,
    save_reference,
    tracked,
)
from paretogait_plugins.solvers.reflex.solver import design_base_state, save_design

from paretogait import paths
from paretogait.errors import InputError
from paretogait.interfaces import Normalization, Problem

ROOT = paths.project_root()


@pytest.fixture(scope="module")
def model(gait2d_subject):
    return gait2d_subject


def half_cycle(model, T=0.3, v=3.0, n=31):
    """A synthetic half cycle: each coordinate a distinct smooth function of time."""
    coords = list(model.coordinate_names())
    t = np.linspace(0.0, T, n)
    q = np.array([0.1 * (k + 1) * np.sin(2 * np.pi * t / (2 * T) + k) for k in range(len(coords))])
    q[coords.index("pelvis_tx")] = v * t
    qd = np.gradient(q, t, axis=1)
    a = np.full((len(model.parameters().muscles), n), 0.1)
    return SimpleNamespace(time=t, signals={"q": q, "qdot": qd, "a": a})


def test_reference_is_the_half_cycle_then_its_mirror(model):
    coords = list(model.coordinate_names())
    tr = half_cycle(model)
    ref = reference_from_trajectory(model, tr)
    assert ref["cycle_duration"] == pytest.approx(0.6) and ref["speed"] == pytest.approx(3.0)
    q = tr.signals["q"]
    for c in tracked(model):
        cyc = np.asarray(ref["cycle"][c])
        assert cyc.shape == (101,)
        assert cyc[0] == pytest.approx(q[coords.index(c), 0])
        assert cyc[50] == pytest.approx(q[coords.index(c), -1])  # 50 %: end of the half cycle
        other = c[:-2] + ("_l" if c.endswith("_r") else "_r") if c[-2:] in ("_r", "_l") else c
        # second half = the first half of the contralateral coordinate (sagittal mirror)
        assert cyc[75] == pytest.approx(np.interp(0.15, tr.time, q[coords.index(other)]), abs=1e-9)
    np.testing.assert_allclose(ref["base_state"]["q"], q[:, 0])
    np.testing.assert_allclose(ref["base_state"]["qdot"], tr.signals["qdot"][:, 0])


def test_reference_files_round_trip_and_bad_files_are_named(model, tmp_path):
    p = tmp_path / "ref.json"
    save_reference(p, reference_from_trajectory(model, half_cycle(model)), study="x")
    ref = load_reference(p, model)
    assert set(ref["cycle"]) == set(tracked(model)) and ref["base_state"]["q"].shape == (len(model.coordinate_names()),)
    with pytest.raises(InputError, match="does not exist"):
        load_reference(tmp_path / "nope.json", model)
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(InputError, match="not valid JSON"):
        load_reference(tmp_path / "bad.json", model)
    doc = json.loads(p.read_text())
    (tmp_path / "other.json").write_text(json.dumps({**doc, "muscles": doc["muscles"][:-1]}))
    with pytest.raises(InputError, match="another model"):
        load_reference(tmp_path / "other.json", model)
    doc["cycle"]["knee_angle_r"] = doc["cycle"]["knee_angle_r"][:50]
    (tmp_path / "short.json").write_text(json.dumps(doc))
    with pytest.raises(InputError, match="wrong size"):
        load_reference(tmp_path / "short.json", model)


def test_initial_state_offsets_the_base_state(model):
    d = ReflexDesign(model, timestep=0.002)
    coords = list(model.coordinate_names())
    base = {k: np.asarray(v) for k, v in reference_from_trajectory(model, half_cycle(model))["base_state"].items()}
    x = d.space.default.copy()
    x[d.space.index["init.knee_angle_r"]] = -0.05
    x[d.space.index["init.hip_flexion_l_vel"]] = 1.0
    x[d.space.index["init.speed_factor"]] = 0.1
    st = d.initial_state(x, 3.0, base)
    i = coords.index("knee_angle_r")
    assert st["q"][i] == pytest.approx(min(max(base["q"][i] - 0.05, -2.0944), 0.1745))
    assert st["q"][coords.index("hip_flexion_r")] == pytest.approx(base["q"][coords.index("hip_flexion_r")])
    j = coords.index("hip_flexion_l")
    assert st["qdot"][j] == pytest.approx(base["qdot"][j] + 1.0)
    assert st["qdot"][coords.index("pelvis_tx")] == pytest.approx(3.3)
    np.testing.assert_allclose(st["a"], base["a"])
    # without a base: the default mid-stride posture, as before
    plain = d.initial_state(d.space.default, 3.0)
    assert plain["qdot"][j] == 0.0 and np.all(plain["a"] == 0.05)


def test_tracking_error_is_the_rms_over_the_tracked_angles(model):
    coords = list(model.coordinate_names())
    qc = np.zeros((len(coords), 101))
    traj = SimpleNamespace(cycle={"q": qc}, labels={"q": tuple(coords)})
    cycle = {c: np.zeros(101) for c in tracked(model)}
    assert tracking_error(traj, cycle) == 0.0
    qc[coords.index("knee_angle_r")] = 0.4  # one of 8 angles off by 0.4 rad
    assert tracking_error(traj, cycle) == pytest.approx(np.sqrt(0.4**2 / 8))
    assert tracking_error(SimpleNamespace(cycle={}, labels={}), cycle) == TRACK_CAP


def test_tracking_term_enters_the_fitness(model):
    problem = Problem(model=model, objectives=[MetabolicRate(), TorqueEffort()], scalarization=WeightedSum(),
                      normalization=Normalization(np.zeros(2), np.array([2e5, 50.0])), token="ref-test")
    d = ReflexDesign(model, timestep=0.002)
    plain = FitnessSettings(speed=1.3, duration=1.5)
    x = d.space.default
    w = np.array([0.5, 0.5])
    f0 = Evaluator(problem, plain, d).score(x, w)
    cycle = {c: np.full(101, 0.3) for c in tracked(model)}
    scored = Evaluator(problem, replace(plain, track_weight=10.0, track_cycle=cycle), d).score(x, w)
    assert scored.time_reached == f0.time_reached
    extra = scored.fitness - f0.fitness
    assert 0.0 < extra <= 10.0 * TRACK_CAP


def test_design_files_carry_their_base_state(model, tmp_path):
    d = ReflexDesign(model, timestep=0.002)
    base = reference_from_trajectory(model, half_cycle(model))["base_state"]
    p = tmp_path / "d.json"
    save_design(p, d.names, d.space.default, base_state=base)
    got = design_base_state(p)
    np.testing.assert_allclose(got["qdot"], base["qdot"])
    save_design(p, d.names, d.space.default)
    assert design_base_state(p) is None
    doc = json.loads(p.read_text())
    doc["base_state"] = {"q": [1.0]}
    p.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="base_state"):
        design_base_state(p)


@pytest.mark.parametrize("name, speed, cycle", [("reference_running_3.5.json", 3.5, (0.4, 0.8)),
                                                ("reference_walking_1.33.json", 1.33, (0.9, 1.3))])
def test_stored_references_fit_the_model_and_describe_their_gait(model, name, speed, cycle):
    """data/reflex/reference_*.json: the collocation predictions the stored designs were shaped from."""
    ref = load_reference(ROOT / "data" / "reflex" / name, model)
    assert ref["speed"] == pytest.approx(speed, rel=0.02)
    assert cycle[0] <= ref["cycle_duration"] <= cycle[1]
    cyc = ref["cycle"]
    knee_flex = -np.asarray(cyc["knee_angle_r"])
    assert np.degrees(knee_flex.max()) > 50.0  # a swing knee (61 / 65 deg)
    assert np.ptp(cyc["hip_flexion_r"]) > 0.6  # rad of hip excursion


def test_reference_cli_bad_input_is_a_one_line_error(tmp_path, capsys):
    from paretogait_plugins.solvers.reflex import reference

    study = str(ROOT / "studies" / "running_collocation.toml")
    assert reference.main([study, "--out", str(tmp_path / "r.json"), "--utopia", "0,0,0,0"]) == 2
    assert "--utopia and --nadir go together" in capsys.readouterr().err
    assert reference.main([str(tmp_path / "missing.toml"), "--out", str(tmp_path / "r.json")]) == 2
    assert capsys.readouterr().err.startswith("error: ")
    assert not (tmp_path / "r.json").exists()
