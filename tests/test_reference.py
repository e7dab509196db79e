"""Reference data: loading the shared files, validation, resampling, model mapping."""

from __future__ import annotations

import dataclasses
import math
import os
import pickle
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

from paretogait.errors import InputError, ReferenceError_
from paretogait.interfaces import Model, ReferenceMap, SignalInfo
from paretogait.paths import shared_data_dir
from paretogait.reference import (
    GRAVITY,
    KNOWN_QUANTITIES,
    Reference,
    ReferenceCurve,
    known_unit,
    load_reference,
    model_curves,
)


@pytest.fixture(scope="module")
def shared() -> Path:
    d = shared_data_dir()
    if not d.is_dir():
        if os.environ.get("CI"):
            pytest.fail(f"shared reference data not found at {d} (required when CI is set)")
        pytest.skip(f"shared reference data not found at {d}; set PARETOGAIT_SHARED_DATA")
    return d


def _at(curve: ReferenceCurve, percent: float) -> float:
    return float(curve.mean[np.flatnonzero(curve.percent == percent)[0]])


# ------------------------------------------------------------ real files
def test_falisse_tidy(shared: Path) -> None:
    ref = load_reference(shared / "falisse2019" / "tidy_falisse2019.csv")
    assert len(ref) == 32
    assert ref.source == shared / "falisse2019" / "tidy_falisse2019.csv"
    assert ref.speed is None
    assert ref.has_sd
    for q in ref:
        c = ref.get(q)
        assert c.unit == known_unit(q)
        np.testing.assert_array_equal(c.percent, np.arange(100.0))
    knee = ref.get("knee_angle")
    assert knee.mean.min() == pytest.approx(-66.2, abs=0.1)
    assert knee.percent[np.argmin(knee.mean)] == 75
    hip = ref.get("hip_flexion")
    assert hip.mean.max() == pytest.approx(27.5, abs=0.1)
    assert hip.mean.min() == pytest.approx(-17.5, abs=0.1)
    assert ref.get("ankle_moment").mean.min() == pytest.approx(-1.46, abs=0.01)
    grf = ref.get("grf_vertical")
    assert grf.mean[:30].max() == pytest.approx(1.01, abs=0.01)
    # swing: structural zeros of the GRF SD are accepted
    assert np.all(grf.sd[80:] == 0) and np.all(grf.mean[80:] == 0)
    assert "emg_soleus" in ref and ref.get("emg_soleus").unit == "a.u."


@pytest.mark.parametrize(
    ("speed", "knee_min", "grf_peak"), [(3, -104.0, 2.40), (4, -120.0, 2.56)]
)
def test_hamner_tidy(shared: Path, speed: int, knee_min: float, grf_peak: float) -> None:
    ref = load_reference(shared / "hamner2013" / f"tidy_hamner2013_{speed}ms.csv")
    assert ref.names == ["pelvis_tilt", "hip_flexion", "knee_angle", "ankle_angle",
                         "lumbar_extension", "grf_vertical", "grf_ap"]
    assert ref.speed == float(speed)
    knee = ref.get("knee_angle")
    np.testing.assert_array_equal(knee.percent, np.arange(101.0))
    assert knee.mean.min() == pytest.approx(knee_min, abs=0.6)
    grf = ref.get("grf_vertical")
    assert grf.mean.max() == pytest.approx(grf_peak, abs=0.01)
    assert grf.percent[np.argmax(grf.mean)] == 16
    assert load_reference(shared / "hamner2013" / "tidy_hamner2013_3ms.csv", speed=3.5).speed == 3.5


def test_moco_coordinates_sto(shared: Path) -> None:
    path = shared / "moco_example2d" / "referenceCoordinates.sto"
    ref = load_reference(path)
    assert ref.names == [
        "pelvis_tilt", "pelvis_tx", "pelvis_ty", "hip_flexion_l", "hip_flexion",
        "knee_angle_l", "knee_angle", "ankle_angle_l", "ankle_angle", "lumbar_extension",
    ]
    assert not ref.has_sd and ref.get("hip_flexion").sd is None
    hip = ref.get("hip_flexion")
    assert hip.unit == "deg"
    assert hip.percent.size == 50
    assert hip.percent[0] == 0 and hip.percent[-1] == 100
    # radians -> degrees for rotations (first row of the file) ...
    assert hip.mean[0] == pytest.approx(math.degrees(0.664226832))
    assert ref.get("knee_angle").mean[0] == pytest.approx(math.degrees(-0.184426289))
    assert ref.get("lumbar_extension").mean[0] == pytest.approx(math.degrees(0.167890235))
    # ... but not for translations
    tx = ref.get("pelvis_tx")
    assert tx.unit == "m" and tx.mean[-1] == pytest.approx(0.62347006)
    assert ref.get("pelvis_ty").mean[0] == pytest.approx(0.88365423)
    assert ref.speed == pytest.approx(0.62347006 / 0.47008941)


def test_moco_grf_sto(shared: Path) -> None:
    path = shared / "moco_example2d" / "referenceGRF.sto"
    with pytest.raises(ReferenceError_, match=r"referenceGRF\.sto.*body_mass"):
        load_reference(path)
    ref = load_reference(path, body_mass=62.0)
    assert ref.names == ["grf_ap", "grf_vertical", "grf_ml", "grf_ap_l", "grf_vertical_l",
                         "grf_ml_l"]
    v = ref.get("grf_vertical")
    assert v.unit == "BW" and v.sd is None
    assert v.mean[0] == pytest.approx(29.04783005 / (62.0 * GRAVITY))
    assert ref.get("grf_ap").mean[0] == pytest.approx(-44.72876818 / (62.0 * GRAVITY))
    assert ref.get("grf_vertical_l").mean[0] == pytest.approx(518.9919061 / (62.0 * GRAVITY))


def test_moco_half_cycle(shared: Path) -> None:
    path = shared / "moco_example2d" / "referenceCoordinates.sto"
    half = load_reference(path)
    ref = load_reference(path, half_cycle=True)
    hip, hip_l = ref.get("hip_flexion"), ref.get("hip_flexion_l")
    assert hip.percent.size == 2 * 50 - 2
    assert hip.percent[49] == 50.0
    # the right leg's second half is the left leg's first half, shifted by 50 %
    np.testing.assert_allclose(hip.mean[50:], half.get("hip_flexion_l").mean[1:-1])
    np.testing.assert_allclose(hip_l.mean[50:], half.get("hip_flexion").mean[1:-1])
    np.testing.assert_allclose(hip.percent[50:], 50.0 + hip.percent[1:49])
    tx = ref.get("pelvis_tx").mean
    assert np.all(np.diff(tx) > 0)  # the pelvis keeps moving forward
    grf = load_reference(shared / "moco_example2d" / "referenceGRF.sto", body_mass=62.0,
                         half_cycle=True)
    assert grf.get("grf_vertical").mean[60:].max() < 0.05  # right swing in the second half


def test_quantities_subset(shared: Path) -> None:
    path = shared / "falisse2019" / "tidy_falisse2019.csv"
    ref = load_reference(path, quantities=["knee_angle", "hip_flexion"])
    assert ref.names == ["knee_angle", "hip_flexion"]
    with pytest.raises(ReferenceError_,
                       match=r"tidy_falisse2019\.csv.*not in the file: knee_angel"):
        load_reference(path, quantities=["knee_angle", "knee_angel"])
    sto = load_reference(shared / "moco_example2d" / "referenceCoordinates.sto",
                         quantities=["knee_angle"])
    assert sto.names == ["knee_angle"]
    with pytest.raises(ReferenceError_, match="not in the file: grf_vertical"):
        load_reference(shared / "moco_example2d" / "referenceCoordinates.sto",
                       quantities=["grf_vertical"])
    with pytest.raises(ReferenceError_, match="list of names"):
        load_reference(path, quantities="knee_angle")  # type: ignore[arg-type]


# ------------------------------------------------------------ bad inputs
HEADER = "quantity,unit,percent_gait_cycle,mean,sd\n"


def _csv(tmp_path: Path, body: str, header: str = HEADER, name: str = "ref.csv") -> Path:
    p = tmp_path / name
    p.write_text(header + body)
    return p


GOOD = "knee_angle,deg,0,-5,2\nknee_angle,deg,50,-10,3\n"


def test_good_small_csv(tmp_path: Path) -> None:
    ref = load_reference(_csv(tmp_path, "knee_angle,deg,50,-10,3\nknee_angle,deg,0,-5,2\n"))
    c = ref.get("knee_angle")  # rows are sorted by percent
    np.testing.assert_array_equal(c.percent, [0, 50])
    np.testing.assert_array_equal(c.mean, [-5, -10])
    np.testing.assert_array_equal(c.sd, [2, 3])


def test_missing_file(tmp_path: Path) -> None:
    p = tmp_path / "nope.csv"
    with pytest.raises(ReferenceError_, match=f"^reference file not found: {p}$"):
        load_reference(p)


@pytest.mark.parametrize("text", ["", "\n\n", HEADER])
def test_empty_file(tmp_path: Path, text: str) -> None:
    p = tmp_path / "empty.csv"
    p.write_text(text)
    with pytest.raises(ReferenceError_, match=r"empty\.csv: empty file"):
        load_reference(p)


def test_missing_columns(tmp_path: Path) -> None:
    p = _csv(tmp_path, "knee_angle,deg,0,-5\n", header="quantity,unit,percent_gait_cycle,mean\n")
    with pytest.raises(ReferenceError_, match=r"ref\.csv: missing columns sd;"):
        load_reference(p)
    p = _csv(tmp_path, "knee_angle,0,-5\n", header="quantity,percent,mean\n")
    with pytest.raises(ReferenceError_, match="missing columns unit, percent_gait_cycle, sd"):
        load_reference(p)


def test_unexpected_column(tmp_path: Path) -> None:
    p = _csv(tmp_path, "knee_angle,deg,0,-5,2,x\n", header=HEADER.strip() + ",note\n")
    with pytest.raises(ReferenceError_, match="unexpected columns note"):
        load_reference(p)


@pytest.mark.parametrize(
    ("row", "column"),
    [("knee_angle,deg,50,abc,3", "mean"), ("knee_angle,deg,50,-10,nan", "sd"),
     ("knee_angle,deg,fifty,-10,3", "percent_gait_cycle"), ("knee_angle,deg,50,,3", "mean")],
)
def test_non_numeric(tmp_path: Path, row: str, column: str) -> None:
    p = _csv(tmp_path, "knee_angle,deg,0,-5,2\n" + row + "\n")
    with pytest.raises(ReferenceError_, match=rf"ref\.csv, line 3: quantity 'knee_angle' has a "
                                              rf"non-numeric or NaN {column}"):
        load_reference(p)


@pytest.mark.parametrize("sd", ["-1", "0"])
def test_bad_sd(tmp_path: Path, sd: str) -> None:
    p = _csv(tmp_path, f"knee_angle,deg,0,-5,2\nknee_angle,deg,40,-10,{sd}\n")
    with pytest.raises(ReferenceError_,
                       match=rf"line 3: quantity 'knee_angle' has sd {sd} at 40 %"):
        load_reference(p)


def test_zero_sd_with_zero_mean_is_accepted(tmp_path: Path) -> None:
    ref = load_reference(_csv(tmp_path, "grf_vertical,BW,0,1,0.1\ngrf_vertical,BW,80,0,0\n"))
    np.testing.assert_array_equal(ref.get("grf_vertical").sd, [0.1, 0.0])


def test_unknown_quantity(tmp_path: Path) -> None:
    p = _csv(tmp_path, "hip_flexon,deg,0,1,1\nhip_flexon,deg,50,2,1\n")
    with pytest.raises(ReferenceError_) as exc:
        load_reference(p)
    msg = str(exc.value)
    assert "ref.csv" in msg and "unknown quantity 'hip_flexon'" in msg
    assert "did you mean 'hip_flexion'?" in msg
    assert "knee_angle" in msg  # lists the known ones
    assert "\n" not in msg
    p = _csv(tmp_path, "knee_angle_r,deg,0,1,1\n")
    with pytest.raises(ReferenceError_, match="did you mean 'knee_angle'.*no suffix"):
        load_reference(p)


def test_unit_mismatch(tmp_path: Path) -> None:
    p = _csv(tmp_path, "knee_angle,rad,0,-0.1,0.02\nknee_angle,rad,50,-0.2,0.03\n")
    with pytest.raises(ReferenceError_, match="'knee_angle' has unit 'rad', but its unit is 'deg'"):
        load_reference(p)
    p = _csv(tmp_path, "grf_vertical,N,0,600,10\n")
    with pytest.raises(ReferenceError_, match="unit 'N', but its unit is 'BW'"):
        load_reference(p)
    p = _csv(tmp_path, "knee_moment,N*m/kg,0,0.1,0.1\nknee_moment,N*m,50,0.2,0.1\n")
    with pytest.raises(ReferenceError_, match="line 3: .*unit 'N\\*m' here and 'N\\*m/kg' above"):
        load_reference(p)


def test_duplicate_percent(tmp_path: Path) -> None:
    p = _csv(tmp_path, GOOD + "knee_angle,deg,50,-11,3\n")
    with pytest.raises(ReferenceError_, match="'knee_angle' has duplicate rows at 50 % "
                                              r"\(lines 3 and 4\)"):
        load_reference(p)


@pytest.mark.parametrize("percent", ["-1", "100.5"])
def test_percent_out_of_range(tmp_path: Path, percent: str) -> None:
    p = _csv(tmp_path, GOOD + f"knee_angle,deg,{percent},-11,3\n")
    with pytest.raises(ReferenceError_, match=rf"line 4: .*percent_gait_cycle {percent} outside"):
        load_reference(p)


def test_single_row(tmp_path: Path) -> None:
    with pytest.raises(ReferenceError_, match="needs at least 2 percent rows"):
        load_reference(_csv(tmp_path, "knee_angle,deg,0,-5,2\n"))


def test_unsupported_extension(tmp_path: Path) -> None:
    p = tmp_path / "ref.txt"
    p.write_text(HEADER + GOOD)
    with pytest.raises(ReferenceError_, match=r"ref\.txt: unsupported file type '\.txt'"):
        load_reference(p)


STO_HEAD = "version=1\nnRows=3\nnColumns=3\ninDegrees=no\nendheader\n"


def _sto(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "ref.sto"
    p.write_text(text)
    return p


def test_sto_errors(tmp_path: Path) -> None:
    rows = "0\t0.1\t0.5\n0.5\t0.2\t0.6\n1\t0.1\t0.5\n"
    cols = "time\thip_flexion_r\t/jointset/knee_l/knee_angle_l/value\n"
    ref = load_reference(_sto(tmp_path, STO_HEAD + cols + rows))
    assert ref.names == ["hip_flexion", "knee_angle_l"]
    np.testing.assert_array_equal(ref.get("hip_flexion").percent, [0, 50, 100])
    np.testing.assert_allclose(ref.get("knee_angle_l").mean, np.degrees([0.5, 0.6, 0.5]))
    deg = load_reference(_sto(tmp_path, STO_HEAD.replace("=no", "=yes") + cols + rows))
    np.testing.assert_allclose(deg.get("hip_flexion").mean, [0.1, 0.2, 0.1])

    cases = {
        "no 'endheader'": "time\thip_flexion_r\n0\t1\n",
        "missing column time": STO_HEAD + "t\thip_flexion_r\n0\t1\n1\t2\n",
        "no inDegrees line": "nRows=2\nendheader\ntime\thip_flexion_r\n0\t1\n1\t2\n",
        "'hip_flexion_r' has a non-numeric or NaN value 'nan' in data row 2":
            STO_HEAD + "time\thip_flexion_r\n0\t1\n0.5\tnan\n1\t2\n",
        "nRows=3 but there are 2 data rows": STO_HEAD + "time\thip_flexion_r\n0\t1\n1\t2\n",
        "time must be strictly increasing":
            STO_HEAD + "time\thip_flexion_r\n0\t1\n0\t2\n1\t2\n",
        "unknown quantity 'RASI_tx'": STO_HEAD + "time\thip_flexion_r\tRASI_tx\n"
                                      "0\t1\t2\n0.5\t1\t2\n1\t1\t2\n",
        "columns 'hip_flexion_r' and '/jointset/hip_r/hip_flexion_r/value' are both":
            STO_HEAD + "time\thip_flexion_r\t/jointset/hip_r/hip_flexion_r/value\n"
                       "0\t1\t1\n0.5\t1\t1\n1\t1\t1\n",
        "empty file": "",
    }
    for message, text in cases.items():
        with pytest.raises(ReferenceError_, match="ref\\.sto") as exc:
            load_reference(_sto(tmp_path, text))
        assert message in str(exc.value)
    # a header without inDegrees is fine when the caller says what it holds
    p = _sto(tmp_path, "endheader\ntime\thip_flexion_r\n0\t1\n1\t2\n")
    np.testing.assert_allclose(load_reference(p, in_degrees=True).get("hip_flexion").mean, [1, 2])
    # an unknown column is not checked when it is not selected
    p = _sto(tmp_path, STO_HEAD + "time\thip_flexion_r\tRASI_tx\n0\t1\t2\n0.5\t1\t2\n1\t1\t2\n")
    assert load_reference(p, quantities=["hip_flexion"]).names == ["hip_flexion"]


def test_known_quantities_table() -> None:
    assert KNOWN_QUANTITIES["knee_angle"] == "deg"
    assert KNOWN_QUANTITIES["pelvis_tx"] == "m"
    assert KNOWN_QUANTITIES["grf_vertical"] == "BW"
    assert KNOWN_QUANTITIES["ankle_moment"] == "N*m/kg"
    assert KNOWN_QUANTITIES["hip_power"] == "W/kg"
    assert known_unit("knee_angle_l") == "deg"
    assert known_unit("emg_soleus") == "a.u."
    assert known_unit("pelvis_tilt_l") is None  # unsided
    assert known_unit("knee") is None


# ------------------------------------------------------------ resampling
def _curve(percent, mean, sd=None, q="knee_angle") -> ReferenceCurve:
    return ReferenceCurve(q, "deg", np.asarray(percent, float), np.asarray(mean, float),
                          None if sd is None else np.asarray(sd, float))


def test_resample_linear_is_exact() -> None:
    p = np.arange(0.0, 91.0, 10.0)
    c = _curve(p, 2 * p + 1, 0.5 + 0.1 * p)
    grid = np.linspace(0, 90, 37)
    r = c.resample(grid)
    np.testing.assert_allclose(r.percent, grid)
    np.testing.assert_allclose(r.mean, 2 * grid + 1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.sd, 0.5 + 0.1 * grid, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(c.resample(p).mean, c.mean)  # exact at its own samples


def test_resample_is_periodic() -> None:
    # samples at 0..99 (Falisse): 100 % is the 0 % sample; 99.5 % halfway across the wrap
    p = np.arange(100.0)
    c = _curve(p, np.sin(2 * np.pi * p / 100) + 3, np.full(100, 2.0))
    r = c.resample([0, 99, 99.5, 100])
    assert r.mean[3] == c.mean[0]
    assert r.mean[2] == pytest.approx(0.5 * (c.mean[99] + c.mean[0]))
    # samples at 10..90 only: 0 % lies 10/20 of the way from the 90 % to the 110 % (= 10 %) sample
    c = _curve([10, 50, 90], [1.0, 5.0, 3.0])
    r = c.resample([0, 5, 95, 100])
    np.testing.assert_allclose(r.mean, [2.0, 1.5, 2.5, 2.0])
    assert r.sd is None
    # samples at 1..100: 0 % is the 100 % sample
    c = _curve([1, 50, 100], [4.0, 0.0, 2.0])
    np.testing.assert_allclose(c.resample([0, 100]).mean, [2.0, 2.0])
    # both ends present (Hamner, 0..100): used as given
    c = _curve([0, 50, 100], [1.0, 0.0, 1.2])
    np.testing.assert_allclose(c.resample([0, 100]).mean, [1.0, 1.2])


def test_resample_reference_and_grid_checks() -> None:
    ref = Reference({"knee_angle": _curve([0, 50], [0, 10], [1, 1]),
                     "hip_flexion": _curve([0, 25, 75], [1, 2, 3], [1, 1, 1], q="hip_flexion")})
    r = ref.resample([0, 25, 50, 75, 100])
    assert r.names == ["knee_angle", "hip_flexion"]
    np.testing.assert_allclose(r.get("knee_angle").mean, [0, 5, 10, 5, 0])
    for bad in ([-1, 50], [0, 101], [[0, 1]], [], [0, np.nan]):
        with pytest.raises(InputError, match="percent grid"):
            ref.resample(bad)


def test_reference_api_and_pickle(tmp_path: Path) -> None:
    ref = load_reference(_csv(tmp_path, GOOD))
    with pytest.raises(ReferenceError_,
                       match="no quantity 'knee_angel'.*did you mean 'knee_angle'"):
        ref.get("knee_angel")
    with pytest.raises(dataclasses.FrozenInstanceError):
        ref.source = None  # type: ignore[misc]
    with pytest.raises(ValueError):
        ref.get("knee_angle").mean[0] = 1.0
    for copy in (pickle.loads(pickle.dumps(ref)), Reference.from_dict(ref.to_dict())):
        assert copy.names == ref.names and copy.source == ref.source
        for q in ref:
            np.testing.assert_array_equal(copy.get(q).mean, ref.get(q).mean)
            np.testing.assert_array_equal(copy.get(q).sd, ref.get(q).sd)
    d = ref.to_dict()
    assert isinstance(d["source"], str)
    assert isinstance(d["quantities"]["knee_angle"]["mean"], np.ndarray)


# ------------------------------------------------------------ model mapping
class FakeModel(Model):
    """Joint angles in radians, knee flexion positive (the opposite of OpenSim)."""

    def __init__(self) -> None:
        pass

    def _signals(self) -> Mapping[str, SignalInfo]:
        return {"q": SignalInfo("q", "rad", ("hip_r", "knee_r")),
                "grf": SignalInfo("grf", "BW", ("right_y",))}

    def reference_maps(self) -> dict[str, ReferenceMap]:
        return {
            "hip_flexion": ReferenceMap("hip_flexion", "q", "hip_r", "rad"),
            "knee_angle": ReferenceMap("knee_angle", "q", "knee_r", "rad", scale=-1.0, offset=0.1),
            "grf_vertical": ReferenceMap("grf_vertical", "grf", "right_y", "BW", scale=2.0),
        }


def test_model_curves_round_trip() -> None:
    knee = _curve([0, 50], [-5.0, -60.0], [2.0, 4.0])
    grf = ReferenceCurve("grf_vertical", "BW", np.array([0.0, 50.0]), np.array([1.0, 0.0]),
                         np.array([0.1, 0.0]))
    ref = Reference({"knee_angle": knee, "grf_vertical": grf})
    out = model_curves(ref, FakeModel())
    signal, channel, mean, sd = out["knee_angle"]
    assert (signal, channel) == ("q", "knee_r")
    np.testing.assert_allclose(mean, -np.radians([-5.0, -60.0]) + 0.1)
    np.testing.assert_allclose(sd, np.radians([2.0, 4.0]))
    # inverting the map gives back the reference in degrees
    np.testing.assert_allclose(np.degrees((mean - 0.1) / -1.0), knee.mean)
    g = out["grf_vertical"]
    np.testing.assert_allclose(g.mean, [2.0, 0.0])
    np.testing.assert_allclose(g.sd, [0.2, 0.0])
    no_sd = Reference({"knee_angle": _curve([0, 50], [-5.0, -60.0])})
    assert model_curves(no_sd, FakeModel())["knee_angle"].sd is None


def test_model_curves_errors() -> None:
    ref = Reference({"ankle_angle": _curve([0, 50], [1, 2], [1, 1], q="ankle_angle")})
    with pytest.raises(ReferenceError_) as exc:
        model_curves(ref, FakeModel())
    assert "ankle_angle" in str(exc.value)
    assert "grf_vertical, hip_flexion, knee_angle" in str(exc.value)

    class NewtonModel(FakeModel):
        def reference_maps(self) -> dict[str, ReferenceMap]:
            return {"grf_vertical": ReferenceMap("grf_vertical", "grf", "right_y", "N")}

    grf = Reference({"grf_vertical": ReferenceCurve("grf_vertical", "BW", np.array([0.0, 50.0]),
                                                    np.array([1.0, 0.0]))})
    with pytest.raises(ReferenceError_, match="cannot convert 'grf_vertical' from 'BW' to 'N'"):
        model_curves(grf, NewtonModel())

    class BadChannel(FakeModel):
        def reference_maps(self) -> dict[str, ReferenceMap]:
            return {"grf_vertical": ReferenceMap("grf_vertical", "grf", "left_y", "BW")}

    with pytest.raises(ReferenceError_, match="channel 'left_y', which the model does not provide"):
        model_curves(grf, BadChannel())
