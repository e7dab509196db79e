"""Reports, OpenSim export, compare and data frames, built from small study files made here.

Three kinds of study: the analytic toy (fast), a coarse-mesh collocation
walking solve (10 mesh intervals, about 8 s) and a short reflex evaluation
(3 s simulated, one CMA-ES generation of 2; about 15 s); the last two are
``slow``.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from paretogait import paths
from paretogait.cli import app
from paretogait.errors import InputError
from paretogait.records import Evaluation, SolveResult
from paretogait.runner import Study
from paretogait.storage import StudyStore, open_study

STUDIES = paths.project_root() / "studies"
runner = CliRunner()


def _run(text: str, folder: Path, name: str) -> Path:
    study_file = folder / f"{name}.toml"
    study_file.write_text(text, encoding="utf-8")
    out = folder / f"{name}.h5"
    Study.from_file(study_file, out=out).run(progress=False)
    return out


@pytest.fixture(scope="module")
def toy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    text = (STUDIES / "quickstart.toml").read_text()
    return _run(text, tmp_path_factory.mktemp("toy"), "toy")


@pytest.fixture(scope="module")
def toy_no_reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    text = (STUDIES / "quickstart.toml").read_text()
    text = text[: text.index("[reference]")] + text[text.index("[executor]"):]
    return _run(text, tmp_path_factory.mktemp("toy_noref"), "toy_noref")


@pytest.fixture(scope="module")
def toy_with_failure(toy: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("toy_fail") / "toy_fail.h5"
    shutil.copy(toy, path)
    with StudyStore.open(path, "a") as store:
        store.append(Evaluation(eval_id=999, w=np.array([0.2, 0.3, 0.5]),
                                result=SolveResult.failed("diverged in the test", status="exception"),
                                deviations=np.array([np.nan])))
    return path


@pytest.fixture(scope="module")
def collocation(tmp_path_factory: pytest.TempPathFactory) -> Path:
    text = (STUDIES / "quickstart_gait.toml").read_text()
    text = text.replace("mesh_intervals = 20", "mesh_intervals = 10")
    return _run(text, tmp_path_factory.mktemp("colloc"), "colloc")


@pytest.fixture(scope="module")
def reflex(tmp_path_factory: pytest.TempPathFactory) -> Path:
    text = (STUDIES / "walking_reflex.toml").read_text()
    text = text.replace("generations = 20", "generations = 1\npopsize = 2\nworkers = 1")
    text = text.replace("duration = 10.0", "duration = 3.0")
    return _run(text, tmp_path_factory.mktemp("reflex"), "reflex")


def _check_images(folder: Path, names: list[str]) -> None:
    for name in names:
        path = folder / name
        assert path.is_file() and path.stat().st_size > 1000, name
        with Image.open(path) as im:
            im.load()
            assert im.size[0] > 100 and im.size[1] > 100


def _check_html(path: Path, images: list[str]) -> None:
    text = path.read_text(encoding="utf-8")
    refs = re.findall(r"""(?:src|href)\s*=\s*["']([^"']*)""", text)
    assert refs, "the page embeds its images"
    assert all(r.startswith("data:image/") for r in refs), refs
    assert "<script" not in text and "<link" not in text and "url(" not in text
    assert "http://" not in text and "https://" not in text
    assert text.count("data:image/") == len(images)


def test_toy_report(toy: Path, tmp_path: Path) -> None:
    from paretogait.report import build_report

    res = build_report(toy, tmp_path / "rep", progress=False)
    best = open_study(toy)
    # the quick start's best evaluation is the one at the twin-experiment weights
    row = list(best.columns["eval_id"]).index(res.eval_id)
    assert np.allclose(best.columns["w"][row], [1 / 6, 2 / 6, 3 / 6], atol=1e-9)
    pngs = ["curves.png", "pareto_objectives.png", "convergence.png"]
    _check_images(tmp_path / "rep", pngs)
    _check_html(tmp_path / "rep" / "report.html", pngs)
    assert "stick_figure.gif" not in res.files
    assert any("no MuJoCo view" in n for n in res.notes)


def test_report_without_reference_leaves_out_bands(toy_no_reference: Path, tmp_path: Path) -> None:
    from paretogait.analysis import open_context, quantity_curves
    from paretogait.report import build_report

    res = build_report(toy_no_reference, tmp_path / "rep", progress=False)
    assert any("No experimental reference" in n and "left out" in n for n in res.notes)
    html = (tmp_path / "rep" / "report.html").read_text()
    assert "experimental bands are left out" in html
    ctx = open_context(open_study(toy_no_reference))
    curves = quantity_curves(ctx, res.eval_id)
    assert curves and all(c.mean is None and c.sd is None for c in curves.values())


def test_cli_bad_input(toy_with_failure: Path, tmp_path: Path) -> None:
    out = tmp_path / "rep"
    r = runner.invoke(app, ["study", "report", str(toy_with_failure), "--out", str(out),
                            "--eval", "12345", "-q"])
    assert r.exit_code == 2 and "no evaluation 12345" in r.output
    assert len(r.output.strip().splitlines()) == 1
    assert not out.exists()
    r = runner.invoke(app, ["study", "report", str(toy_with_failure), "--out", str(out),
                            "--eval", "999", "-q"])
    assert r.exit_code == 2 and "evaluation 999 failed" in r.output and "no curves" in r.output
    assert not out.exists()
    a_file = tmp_path / "file.txt"
    a_file.write_text("keep me")
    r = runner.invoke(app, ["study", "report", str(toy_with_failure), "--out", str(a_file), "-q"])
    assert r.exit_code == 2 and "is a file" in r.output
    assert a_file.read_text() == "keep me"
    r = runner.invoke(app, ["study", "report", str(toy_with_failure), "--out", str(out), "-q"])
    assert r.exit_code == 0, r.output
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    (out / "report.html").write_text("edited by hand")
    r = runner.invoke(app, ["study", "report", str(toy_with_failure), "--out", str(out), "-q"])
    assert r.exit_code == 2 and "--force" in r.output
    assert (out / "report.html").read_text() == "edited by hand"
    r = runner.invoke(app, ["study", "report", str(toy_with_failure), "--out", str(out), "-q",
                            "--force"])
    assert r.exit_code == 0
    assert (out / "report.html").read_bytes() != b"edited by hand"
    assert set(before) == {p.name for p in out.iterdir()}
    r = runner.invoke(app, ["study", "report", str(tmp_path / "missing.h5"), "--out",
                            str(tmp_path / "other")])
    assert r.exit_code == 2 and "not found" in r.output


def test_dataframe_and_cycles(toy_with_failure: Path) -> None:
    pytest.importorskip("pandas")
    pytest.importorskip("xarray")
    st = open_study(toy_with_failure)
    df = st.to_dataframe(fit=True)
    assert len(df) == st.n
    for col in ("eval_id", "role", "state", "w_toy_distance", "F_toy_distance",
                "Fnorm_toy_distance", "dev_dev_curve", "deviation", "wall_time",
                "r2_toy_x0", "rmse_toy_x1"):
        assert col in df.columns, col
    failed = df[df.eval_id == 999].iloc[0]
    assert failed.state == "FAIL" and np.isnan(failed.F_toy_distance) and np.isnan(failed.r2_toy_x0)
    best = df.loc[df.deviation.idxmin()]
    assert best.r2_toy_x0 > 0.999999  # the twin experiment: the best curve is the reference's
    ds = st.cycles(int(best.eval_id))
    assert set(ds.quantity.values) == {"toy_x0", "toy_x1"}
    assert ds.predicted.dims == ("quantity", "percent") and ds.percent.size == 101
    assert np.allclose(ds.predicted.values, ds["mean"].values, atol=1e-6)
    tidy = st.cycles(int(best.eval_id), tidy=True)
    assert list(tidy.columns) == ["quantity", "unit", "percent_gait_cycle", "predicted", "mean",
                                  "sd"]
    assert len(tidy) == 2 * 101
    with pytest.raises(InputError, match="evaluation 999 failed"):
        st.cycles(999)


def test_storage_doc_analysis_snippet(toy: Path) -> None:
    pytest.importorskip("pandas")
    pytest.importorskip("xarray")
    import contextlib
    import io

    doc = (paths.project_root() / "docs" / "storage.md").read_text(encoding="utf-8")
    section = doc.split('<a id="analysis"></a>', 1)[1].split("<a id=", 1)[0]
    code = re.findall(r"```python\n(.*?)```", section, flags=re.DOTALL)
    assert len(code) == 1 and '"out/quickstart.h5"' in code[0]
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        exec(code[0].replace('"out/quickstart.h5"', repr(str(toy))), {"__name__": "snippet"})  # noqa: S102 - the doc snippet
    assert "deviation" in printed.getvalue()


def test_compare(toy: Path, toy_no_reference: Path, tmp_path: Path) -> None:
    r = runner.invoke(app, ["study", "compare", str(toy), str(toy_no_reference), "--out",
                            str(tmp_path / "cmp")])
    assert r.exit_code == 0, r.output
    _check_images(tmp_path / "cmp", ["compare.png"])
    _check_html(tmp_path / "cmp" / "compare.html", ["compare.png"])
    r = runner.invoke(app, ["study", "compare", str(toy), "--out", str(tmp_path / "cmp2")])
    assert r.exit_code == 2 and "at least two" in r.output


def _labels_have_units(fig) -> None:  # fig: a matplotlib Figure
    """Every axis label ends in ``[unit]``; each figure has x and y labels (a scatter
    matrix labels its outer row and column only)."""
    xs, ys = [], []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            if label:
                assert re.search(r"\[[^\]]+\]$", label), f"label without a unit: {label!r}"
        xs.append(ax.get_xlabel())
        ys.append(ax.get_ylabel())
    assert any(xs) and any(ys)


@pytest.mark.slow
def test_collocation_report(collocation: Path, tmp_path: Path) -> None:
    from paretogait.analysis import open_context, quantity_curves
    from paretogait.report import build_report, figures

    res = build_report(collocation, tmp_path / "rep", progress=False, instants=17)
    pngs = ["kinematics.png", "grf.png", "moments.png", "activations.png", "convergence.png"]
    _check_images(tmp_path / "rep", pngs)
    _check_html(tmp_path / "rep" / "report.html", [*pngs, "stick_figure.gif"])
    with Image.open(tmp_path / "rep" / "stick_figure.gif") as gif:
        assert gif.n_frames == 17 == res.gif_frames
    ctx = open_context(open_study(collocation))
    curves = quantity_curves(ctx, res.eval_id)
    assert set(figures.ANGLES + figures.FORCES + figures.MOMENTS) <= set(curves)
    for q in figures.ANGLES + figures.FORCES + figures.MOMENTS:
        assert curves[q].mean is not None and curves[q].sd is not None
    assert curves["knee_angle"].unit == "deg" and curves["grf_vertical"].unit == "BW"
    # a periodic gait: over the cycle each foot carries half the body weight on average
    # (the two feet together one); the knee flexes in swing
    c = curves["grf_vertical"]
    assert np.trapezoid(c.predicted, c.percent) / 100.0 == pytest.approx(0.5, rel=0.1)
    assert curves["knee_angle"].predicted.min() < -30.0
    for fig in (figures.curve_figure(curves, figures.ANGLES, "t"),
                figures.curve_figure(curves, figures.FORCES, "t"),
                figures.curve_figure(curves, figures.MOMENTS, "t")):
        _labels_have_units(fig)
    import json

    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert 1.2 < summary["gait"]["speed"] < 1.45  # prescribed 1.33 m/s
    assert 40 < summary["gait"]["stance_percent"] < 80
    assert set(summary["fit"]) >= {"hip_flexion", "knee_angle", "grf_vertical"}


@pytest.mark.slow
def test_opensim_export_round_trip(collocation: Path, tmp_path: Path) -> None:
    from paretogait.analysis import open_context, quantity_curves
    from paretogait.reference import load_reference

    out = tmp_path / "osim"
    r = runner.invoke(app, ["study", "export", str(collocation), "--opensim", str(out)])
    assert r.exit_code == 0, r.output
    motion = next(out.glob("*_motion.mot"))
    grf = next(out.glob("*_grf.mot"))
    head = motion.read_text().splitlines()
    assert "inDegrees=yes" in head and "endheader" in head
    columns = head[head.index("endheader") + 1].split("\t")
    assert columns[0] == "time"
    assert {"pelvis_tilt", "pelvis_tx", "pelvis_ty", "hip_flexion_r", "knee_angle_r",
            "ankle_angle_r", "hip_flexion_l", "knee_angle_l", "ankle_angle_l"} <= set(columns)
    gcols = grf.read_text().splitlines()[6].split("\t")
    for side in "rl":
        for k in ("vx", "vy", "vz", "px", "py", "pz"):
            assert f"ground_force_{side}_{k}" in gcols
    assert (out / grf.name.replace(".mot", ".xml")).is_file()
    ctx = open_context(open_study(collocation))
    eval_id = int(open_study(collocation).columns["eval_id"][0])
    curves = quantity_curves(ctx, eval_id)
    angles = ["pelvis_tilt", "lumbar_extension", "hip_flexion", "knee_angle", "ankle_angle"]
    back = load_reference(motion, quantities=angles)
    for q in angles:
        c = back.get(q)
        assert np.allclose(c.percent, curves[q].percent, atol=1e-6)
        assert np.allclose(c.mean, curves[q].predicted, atol=1e-6), q
    from paretogait.reference import GRAVITY

    # the stored forces in N, read back in body weights of the model's own weight
    forces = load_reference(grf, quantities=["grf_vertical", "grf_ap"],
                            body_mass=ctx.model.weight / GRAVITY)
    for q in ("grf_vertical", "grf_ap"):
        assert np.allclose(forces.get(q).mean, curves[q].predicted, atol=1e-6), q
    r = runner.invoke(app, ["study", "export", str(collocation), "--opensim", str(out)])
    assert r.exit_code == 2 and "--force" in r.output


@pytest.mark.slow
def test_reflex_report(reflex: Path, tmp_path: Path) -> None:
    from paretogait.report import build_report

    res = build_report(reflex, tmp_path / "rep", progress=False, instants=9)
    pngs = ["kinematics.png", "grf.png", "activations.png", "fsm.png", "cma.png"]
    _check_images(tmp_path / "rep", pngs)
    with Image.open(tmp_path / "rep" / "stick_figure.gif") as gif:
        assert gif.n_frames == 9
    # walking_reflex has no joint-moment metric but the reference has moments: drawn too
    assert "moments.png" in res.files
    html = (tmp_path / "rep" / "report.html").read_text()
    assert "Reflex controller state machine" in html and "CMA-ES fitness" in html


def test_gif_needs_two_instants(toy: Path) -> None:
    from paretogait.analysis import open_context
    from paretogait.report import animation

    ctx = open_context(open_study(toy))
    assert "no MuJoCo view" in animation.can_animate(ctx.model, ctx.trajectory(0))


def test_every_figure_labels_its_axes_with_units() -> None:
    from paretogait.analysis import QuantityCurve
    from paretogait.report import figures

    p = np.linspace(0, 100, 101)
    curves = {q: QuantityCurve(q, "deg", p, np.sin(p / 16), np.cos(p / 16), np.full(101, 0.1))
              for q in figures.ANGLES}
    rng = np.random.default_rng(0)
    made = [
        figures.curve_figure(curves, figures.ANGLES, "t"),
        figures.activation_figure(p, {"soleus_r": np.abs(np.sin(p / 30))},
                                  {"soleus_r": ("emg_soleus", np.abs(np.cos(p / 30)))}),
        figures.scatter_matrix(rng.random((20, 3)), ["a", "b", "c"], rng.random(20) < 0.3, "t"),
        figures.convergence_figure(np.arange(20), rng.random(20), rng.random((20, 3)),
                                   ["a", "b", "c"]),
        figures.fsm_figure(np.linspace(0, 1, 50), {"right": np.arange(50) % 4,
                                                    "left": (np.arange(50) + 2) % 4},
                           ["early_stance", "late_stance", "early_swing", "late_swing"]),
        figures.cma_figure(np.arange(1, 6), {"best so far": np.arange(5.0)[::-1]}),
        figures.compare_figure([("a", curves), ("b", curves)], figures.ANGLES, "t"),
    ]
    import matplotlib.pyplot as plt

    for fig in made:
        _labels_have_units(fig)
        # the experimental band is drawn under the predicted curve
        for ax in fig.axes:
            bands = [c for c in ax.collections if type(c).__name__ in ("PolyCollection",
                                                                      "FillBetweenPolyCollection")]
            lines = [ln for ln in ax.get_lines() if ln.get_color() == "#c0392b"]
            if bands and lines:
                assert max(b.get_zorder() for b in bands) < min(ln.get_zorder() for ln in lines)
        plt.close(fig)


def test_reference_units_invert_the_model_maps() -> None:
    """What the report draws (reference units) is the inverse of what the metrics compare."""
    from paretogait_plugins.models.gait2d import Gait2D

    from paretogait.analysis import _to_reference_units
    from paretogait.reference import load_reference, model_curves

    model = Gait2D(body_mass=62.0, height=1.70)
    ref = load_reference(paths.data_dir() / "references" / "tidy_falisse2019.csv")
    maps = model.reference_maps()
    ref = ref.select([q for q in ref if q in maps])
    in_model = model_curves(ref, model)
    assert {"knee_angle", "grf_vertical", "ankle_moment"} <= set(in_model)
    for q, mc in in_model.items():
        back = _to_reference_units(mc.mean, maps[q], ref.get(q).unit)
        assert np.allclose(back, ref.get(q).mean, rtol=1e-12, atol=1e-12), q
    # and the units really differ in between: knee angle in rad, vertical GRF in N
    assert np.max(np.abs(in_model["knee_angle"].mean)) < 2.0
    assert np.max(in_model["grf_vertical"].mean) > 500.0
