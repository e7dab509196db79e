"""The rms_sd metric (seed 000, equation 5)."""

from __future__ import annotations

import math
import os
import pickle
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest
from paretogait_plugins.metrics.rms_sd import RmsSd

from paretogait import registry
from paretogait.errors import ConfigError, InputError, ReferenceError_
from paretogait.interfaces import Model, ReferenceMap, SignalInfo
from paretogait.paths import shared_data_dir
from paretogait.records import Trajectory
from paretogait.reference import Reference, ReferenceCurve, load_reference

GRID = np.array([0.0, 25.0, 50.0, 75.0])


class FakeModel(Model):
    """Angles in radians with knee flexion positive; GRF in body weights."""

    def __init__(self) -> None:
        pass

    def _signals(self) -> Mapping[str, SignalInfo]:
        return {"q": SignalInfo("q", "rad", ("hip_r", "knee_r", "ankle_r")),
                "grf": SignalInfo("grf", "BW", ("right_y",))}

    def reference_maps(self) -> dict[str, ReferenceMap]:
        return {
            "hip_flexion": ReferenceMap("hip_flexion", "q", "hip_r", "rad"),
            "knee_angle": ReferenceMap("knee_angle", "q", "knee_r", "rad", scale=-1.0, offset=0.1),
            "ankle_angle": ReferenceMap("ankle_angle", "q", "ankle_r", "rad"),
            "grf_vertical": ReferenceMap("grf_vertical", "grf", "right_y", "BW"),
        }


def to_model(quantity: str, degrees: np.ndarray) -> np.ndarray:
    """Map reference values (deg) into FakeModel units, independently of paretogait.reference."""
    if quantity == "knee_angle":
        return -np.radians(degrees) + 0.1
    return np.radians(degrees)


def curve(q: str, mean, sd) -> ReferenceCurve:
    return ReferenceCurve(q, "deg", GRID, np.asarray(mean, float), np.asarray(sd, float))


def trajectory(percent, hip, knee, ankle=None) -> Trajectory:
    percent = np.asarray(percent, float)
    ankle = np.zeros_like(percent) if ankle is None else ankle
    q = np.vstack([hip, knee, ankle])
    return Trajectory(time=np.array([0.0, 1.0]), signals={}, percent=percent,
                      cycle={"q": q}, labels={"q": ("hip_r", "knee_r", "ankle_r")})


@pytest.fixture
def ref() -> Reference:
    return Reference({
        "hip_flexion": curve("hip_flexion", [10, 20, 30, 40], [1, 1, 1, 1]),
        "knee_angle": curve("knee_angle", [-5, -10, -60, -20], [1, 2, 2, 1]),
    })


def test_hand_computed_value(ref: Reference) -> None:
    # hip: error [0, 0, 0, 2] deg -> rms 1;  rms(sd) = 1              -> 1
    # knee: error 1 deg everywhere -> rms 1; rms(sd) = sqrt(10/4)     -> 1/sqrt(2.5)
    hip = to_model("hip_flexion", np.array([10, 20, 30, 42.0]))
    knee = to_model("knee_angle", np.array([-4, -11, -59, -21.0]))
    metric = RmsSd(quantities=["hip_flexion", "knee_angle"])
    value = metric.evaluate(trajectory(GRID, hip, knee), ref, FakeModel())
    assert value == pytest.approx((1.0 + 1.0 / math.sqrt(2.5)) / 2, rel=1e-12)
    only_hip = RmsSd(quantities=["hip_flexion"]).evaluate(trajectory(GRID, hip, knee), ref,
                                                          FakeModel())
    assert only_hip == pytest.approx(1.0, rel=1e-12)


def test_zero_when_sim_equals_mean(ref: Reference) -> None:
    hip = to_model("hip_flexion", ref.get("hip_flexion").mean)
    knee = to_model("knee_angle", ref.get("knee_angle").mean)
    value = RmsSd(quantities=["hip_flexion", "knee_angle"]).evaluate(
        trajectory(GRID, hip, knee), ref, FakeModel())
    assert value == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("k", [0.5, 1.0, 2.0, -3.0])
def test_scales_with_k_sd(k: float) -> None:
    const = Reference({
        "hip_flexion": curve("hip_flexion", [10, 20, 30, 40], [2, 2, 2, 2]),
        "knee_angle": curve("knee_angle", [-5, -10, -60, -20], [3, 3, 3, 3]),
    })
    hip = to_model("hip_flexion", np.array([10, 20, 30, 40.0]) + k * 2)
    knee = to_model("knee_angle", np.array([-5, -10, -60, -20.0]) + k * 3)
    value = RmsSd(quantities=["hip_flexion", "knee_angle"]).evaluate(
        trajectory(GRID, hip, knee), const, FakeModel())
    assert value == pytest.approx(abs(k), rel=1e-12)


def test_k_sd_with_varying_sd(ref: Reference) -> None:
    # rms(k * sd) / rms(sd) = |k| whatever the shape of sd
    k = 1.5
    knee = ref.get("knee_angle")
    sim = to_model("knee_angle", knee.mean + k * knee.sd)
    value = RmsSd(quantities=["knee_angle"]).evaluate(
        trajectory(GRID, np.zeros(4), sim), ref, FakeModel())
    assert value == pytest.approx(k, rel=1e-12)


def test_reference_is_resampled_onto_trajectory_grid(ref: Reference) -> None:
    # trajectory on 0, 12.5, ..., 100 %: the reference interpolated linearly, 100 % = 0 %
    percent = np.linspace(0.0, 100.0, 9)
    xp = np.append(GRID, 100.0)
    hip_ref = np.interp(percent, xp, [10, 20, 30, 40, 10])
    knee_ref = np.interp(percent, xp, [-5, -10, -60, -20, -5])
    metric = RmsSd(quantities=["hip_flexion", "knee_angle"])
    traj = trajectory(percent, to_model("hip_flexion", hip_ref), to_model("knee_angle", knee_ref))
    assert metric.evaluate(traj, ref, FakeModel()) == pytest.approx(0.0, abs=1e-12)
    # one degree off everywhere on the hip only: (1 / rms(sd_hip) + 0) / 2 with sd_hip = 1
    traj = trajectory(percent, to_model("hip_flexion", hip_ref + 1.0),
                      to_model("knee_angle", knee_ref))
    assert metric.evaluate(traj, ref, FakeModel()) == pytest.approx(0.5, rel=1e-12)


def test_errors(ref: Reference) -> None:
    traj = trajectory(GRID, np.zeros(4), np.zeros(4))
    model = FakeModel()
    with pytest.raises(ReferenceError_, match="no quantity 'ankle_angle'"):
        RmsSd(quantities=["ankle_angle"]).evaluate(traj, ref, model)
    no_sd = Reference({"hip_flexion": ReferenceCurve("hip_flexion", "deg", GRID, np.ones(4))},
                      source=Path("referenceCoordinates.sto"))
    with pytest.raises(ReferenceError_, match="needs the SD of hip_flexion.*referenceCoordinates"):
        RmsSd(quantities=["hip_flexion"]).evaluate(traj, no_sd, model)
    grf = Reference({"grf_vertical": ReferenceCurve("grf_vertical", "BW", GRID, np.ones(4),
                                                    np.full(4, 0.1))})
    with pytest.raises(InputError, match="trajectory lacks quantity 'grf_vertical'.*'grf'"):
        RmsSd(quantities=["grf_vertical"]).evaluate(traj, grf, model)
    no_cycle = Trajectory(time=np.array([0.0, 1.0]), signals={})
    with pytest.raises(InputError, match="full cycle"):
        RmsSd(quantities=["hip_flexion"]).evaluate(no_cycle, ref, model)
    nan = trajectory(GRID, np.array([0, np.nan, 0, 0]), np.zeros(4))
    with pytest.raises(InputError, match="'hip_flexion' has non-finite"):
        RmsSd(quantities=["hip_flexion"]).evaluate(nan, ref, model)
    for bad in ([], "hip_flexion", ["hip_flexion", "hip_flexion"], [1]):
        # declared in the signature, checked when the study is built
        with pytest.raises(ConfigError, match=r"^m\.quantities"):
            registry.create("metrics", "rms_sd", {"quantities": bad}, where="m")
    zero = Reference({"hip_flexion": curve("hip_flexion", [0, 0, 0, 0], [0, 0, 0, 0])})
    with pytest.raises(ReferenceError_, match="SD of 'hip_flexion' is zero"):
        RmsSd(quantities=["hip_flexion"]).evaluate(traj, zero, model)
    with pytest.raises(InputError, match="needs a paretogait.reference.Reference"):
        RmsSd(quantities=["hip_flexion"]).evaluate(traj, {"hip_flexion": 1}, model)


def test_plugin_contract() -> None:
    metric = registry.create("metrics", "rms_sd", {"quantities": ["knee_angle"]})
    assert isinstance(metric, RmsSd)
    assert metric.get_params() == {"quantities": ["knee_angle"]}
    assert pickle.loads(pickle.dumps(metric)).quantities == ["knee_angle"]
    with pytest.raises(TypeError):
        RmsSd(["knee_angle"])  # type: ignore[misc]  # keyword-only


def test_falisse_mean_plus_one_sd() -> None:
    d = shared_data_dir()
    if not d.is_dir():
        if os.environ.get("CI"):
            pytest.fail(f"shared reference data not found at {d} (required when CI is set)")
        pytest.skip(f"shared reference data not found at {d}")
    names = ["hip_flexion", "knee_angle", "ankle_angle"]
    ref = load_reference(d / "falisse2019" / "tidy_falisse2019.csv", quantities=names)
    percent = np.arange(100.0)
    curves = {q: ref.get(q) for q in names}
    metric = RmsSd(quantities=names)
    exact = trajectory(percent, *(to_model(q, curves[q].mean) for q in names))
    assert metric.evaluate(exact, ref, FakeModel()) == pytest.approx(0.0, abs=1e-12)
    off = trajectory(percent, *(to_model(q, curves[q].mean + curves[q].sd) for q in names))
    assert metric.evaluate(off, ref, FakeModel()) == pytest.approx(1.0, rel=1e-12)


def test_report_per_quantity_hand_computed(ref: Reference) -> None:
    # hip: error [0, 0, 0, -2] deg, sd 1: rmse 1 deg, term 1, rmse_sd 1,
    #      R^2 = 1 - 4 / sum((m - 25)^2) = 1 - 4/500
    # knee (mapped with scale -1, in rad): error +-1 deg, sd [1, 2, 2, 1]: rmse 1 deg,
    #      term 1/sqrt(2.5), rmse_sd = sqrt((1 + 1/4 + 1/4 + 1)/4), R^2 = 1 - 4/1868.75
    hip = to_model("hip_flexion", np.array([10, 20, 30, 42.0]))
    knee = to_model("knee_angle", np.array([-4, -11, -59, -21.0]))
    metric = RmsSd(quantities=["hip_flexion", "knee_angle"])
    traj = trajectory(GRID, hip, knee)
    rep = metric.report(traj, ref, FakeModel())
    assert set(rep) == {"hip_flexion", "knee_angle"}
    h, k = rep["hip_flexion"], rep["knee_angle"]
    assert h["term"] == pytest.approx(1.0, rel=1e-12)
    assert h["rmse"] == pytest.approx(1.0, rel=1e-12)  # deg, the reference's unit
    assert h["rmse_sd"] == pytest.approx(1.0, rel=1e-12)
    assert h["r2"] == pytest.approx(1 - 4 / 500, rel=1e-12)
    assert k["term"] == pytest.approx(1 / math.sqrt(2.5), rel=1e-12)
    assert k["rmse"] == pytest.approx(1.0, rel=1e-12)
    assert k["rmse_sd"] == pytest.approx(math.sqrt(0.625), rel=1e-12)
    assert k["r2"] == pytest.approx(1 - 4 / 1868.75, rel=1e-12)
    # the metric is the mean of the eq.-5 terms
    assert metric.evaluate(traj, ref, FakeModel()) == pytest.approx(
        (h["term"] + k["term"]) / 2, rel=1e-12)
