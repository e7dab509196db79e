"""The study runner on the analytic toy lower level (closed-form answers)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from paretogait import Study, open_study
from paretogait.errors import ConfigError, ReferenceError_, StoreError
from paretogait.testing.toy import chebyshev_two_anchor


def test_chebyshev_matches_closed_form(toy_two, tmp_path: Path) -> None:
    study = Study.from_file(toy_two(), out=tmp_path / "s.h5")
    summary = study.run(progress=False)
    st = open_study(tmp_path / "s.h5")
    assert summary.n_evaluations == 5 and summary.n_failed == 0
    # anchors: J(e_1) = (0, 1), J(e_2) = (1, 0) -> utopia 0, nadir 1
    np.testing.assert_allclose(st.normalization.utopia, [0, 0], atol=1e-9)
    np.testing.assert_allclose(st.normalization.nadir, [1, 1], atol=1e-9)
    rows = st.rows("search")
    for r in rows:
        w = st.columns["w"][r]
        if w.min() == 0:
            continue  # weakly Pareto-optimal corners: Chebyshev is not unique there
        np.testing.assert_allclose(st.columns["F"][r], chebyshev_two_anchor(w), atol=1e-6)
    # every interior lattice point lies on the front sqrt(J1) + sqrt(J2) = 1
    F = st.columns["F"][rows]
    assert np.allclose(np.sqrt(F[:, 0]) + np.sqrt(F[:, 1]), 1.0, atol=1e-5)
    assert len(st.pareto_objective) == 5


def test_identical_weights_are_solved_once(toy_two, tmp_path: Path) -> None:
    log = tmp_path / "solves.log"
    path = toy_two(
        search='name = "fixed"\nweights = [[0.5, 0.5], [0.25, 0.75], [0.5, 0.5], [0.25, 0.75]]',
        solver_extra=f'log_path = "{log}"',
    )
    summary = Study.from_file(path, out=tmp_path / "s.h5").run(progress=False)
    lines = log.read_text().splitlines()
    # 2 anchors + 2 distinct weight vectors
    assert len(lines) == 4
    assert summary.n_evaluations == 2


def test_failed_solves_are_stored_and_the_study_goes_on(toy_two, tmp_path: Path) -> None:
    path = toy_two(search='name = "lattice"\ndivisions = 2', solver_extra="max_iter = 0",
                   extra='[normalization]\nkind = "none"\n')
    summary = Study.from_file(path, out=tmp_path / "s.h5").run(progress=False)
    st = open_study(tmp_path / "s.h5")
    assert summary.n_evaluations == 3 and summary.n_failed == 3
    assert set(st.columns["state"]) == {"FAIL"}
    assert all("Maximum_Iterations_Exceeded" in s for s in st.columns["status"])
    assert np.all(np.isnan(st.columns["F"]))


def test_failed_anchor_is_a_clear_error(toy_two, tmp_path: Path) -> None:
    path = toy_two(solver_extra="max_iter = 0")
    with pytest.raises(Exception, match="anchor solve of objective 0"):
        Study.from_file(path, out=tmp_path / "s.h5").run(progress=False)
    # the failed anchors are data in the file
    st = open_study(tmp_path / "s.h5")
    assert set(st.columns["role"]) == {"anchor"} and set(st.columns["state"]) == {"FAIL"}


def test_resume_continues_and_solves_nothing_twice(toy_two, tmp_path: Path) -> None:
    log = tmp_path / "solves.log"
    first = toy_two(search='name = "lattice"\ndivisions = 4', solver_extra=f'log_path = "{log}"')
    out = tmp_path / "s.h5"
    Study.from_file(first, out=out).run(progress=False)
    n_first = len(log.read_text().splitlines())
    summary = Study.from_file(first, out=out, resume=True).run(progress=False)
    assert summary.n_new == 0
    assert len(log.read_text().splitlines()) == n_first


def test_resume_refuses_another_study(toy_two, tmp_path: Path, write_study) -> None:
    out = tmp_path / "s.h5"
    Study.from_file(toy_two(), out=out).run(progress=False)
    other = write_study(toy_two().read_text().replace("divisions = 4", "divisions = 5"),
                        name="other.toml")
    with pytest.raises(StoreError, match="different study"):
        Study.from_file(other, out=out, resume=True).run(progress=False)
    assert open_study(out).n == 2 + 5  # untouched


def test_existing_file_is_never_overwritten(toy_two, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    Study.from_file(toy_two(), out=out).run(progress=False)
    before = out.read_bytes()
    with pytest.raises(StoreError, match="already exists"):
        Study.from_file(toy_two(), out=out)
    assert out.read_bytes() == before


def test_warm_start_comes_from_the_nearest_weights(toy_two, tmp_path: Path) -> None:
    study = Study.from_file(toy_two(), out=tmp_path / "s.h5")
    from paretogait.records import Evaluation, SolveResult

    def ev(w, x):
        res = SolveResult("COMPLETE", np.zeros(2), solution={"x": np.array(x)})
        return Evaluation(0, np.array(w), res, np.array([]))

    done = {1: ev([0.9, 0.1], [1.0]), 2: ev([0.2, 0.8], [2.0]), 3: ev([0.5, 0.5], [3.0])}
    warm = study._nearest(done, np.array([0.3, 0.7]))
    assert warm is not None and warm.solution["x"][0] == 2.0


def test_twin_experiment_reference_gives_zero_deviation_at_the_true_weights(
    toy_two, tmp_path: Path
) -> None:
    """A reference predicted from known weights: the deviation vanishes there only."""
    from paretogait.testing.toy import ToyPointModel

    w_true = np.array([0.25, 0.75])
    F = chebyshev_two_anchor(w_true)
    x = np.array([np.sqrt(F[0]), 0.0])  # the point on the segment with J1 = s^2
    percent = np.linspace(0, 100, 101)
    curve = ToyPointModel(dim=2).curve(x, percent)
    ref = tmp_path / "twin.csv"
    lines = ["quantity,unit,percent_gait_cycle,mean,sd"]
    for k in range(2):
        lines += [f"toy_x{k},1,{p:g},{curve[k, i]:.12g},0.1" for i, p in enumerate(percent)]
    ref.write_text("\n".join(lines) + "\n")
    path = toy_two(
        search='name = "fixed"\nweights = [[0.25, 0.75], [0.5, 0.5], [0.75, 0.25]]',
        extra=f'[reference]\npath = "{ref}"\n[[reference.metrics]]\nname = "rms_sd"\n'
        f'label = "dev_curve"\nquantities = ["toy_x0", "toy_x1"]\n',
    )
    summary = Study.from_file(path, out=tmp_path / "s.h5").run(progress=False)
    st = open_study(tmp_path / "s.h5")
    rows = st.rows("search")
    dev = st.columns["deviations"][rows, 0]
    w = st.columns["w"][rows]
    best = rows[np.argmin(dev)]
    np.testing.assert_allclose(st.columns["w"][best], w_true)
    assert dev.min() < 1e-5 and np.sort(dev)[1] > 0.1
    assert summary.best_eval_id == st.columns["eval_id"][best]
    assert st.metric_labels == ["dev_curve"]
    assert np.all(w.sum(axis=1) == pytest.approx(1.0))


def test_missing_reference_file(toy_two, tmp_path: Path) -> None:
    path = toy_two(extra='[reference]\npath = "nope.csv"\n[[reference.metrics]]\nname = "rms_sd"\n'
                   'quantities = ["toy_x0"]\n')
    with pytest.raises(ReferenceError_, match="reference file not found: .*nope.csv"):
        Study.from_file(path, out=tmp_path / "s.h5")
    assert not (tmp_path / "s.h5").exists()


def test_bad_weights_are_found_before_solving(toy_two, tmp_path: Path) -> None:
    for weights, msg in (("[[0.5, 0.6]]", "sum to 1"), ("[[1.5, -0.5]]", ">= 0"),
                         ("[[0.2, 0.3, 0.5]]", "2 entries")):
        path = toy_two(search=f'name = "fixed"\nweights = {weights}')
        with pytest.raises(ConfigError, match=msg):
            Study.from_file(path, out=tmp_path / "s.h5")


def test_stored_trajectory_round_trips(toy_two, tmp_path: Path) -> None:
    from paretogait.storage import StudyStore

    Study.from_file(toy_two(search='name = "fixed"\nweights = [[0.5, 0.5]]'),
                    out=tmp_path / "s.h5").run(progress=False)
    with StudyStore.open(tmp_path / "s.h5") as store:
        cols = store.read_columns()
        row = int(np.flatnonzero(cols["role"] == "search")[0])
        traj = store.read_trajectory(int(cols["eval_id"][row]))
        sol = store.read_solution(int(cols["eval_id"][row]))
    assert traj is not None and traj.percent is not None
    x = sol["x"]
    np.testing.assert_allclose(traj.signals["x"][:, 0], x)
    np.testing.assert_allclose(traj.cycle["curve"][0], x[0] * np.sin(2 * np.pi * traj.percent / 100))
    np.testing.assert_allclose(x, [0.5, 0.0], atol=1e-6)


# ------------------------------------------------------------ resume identity
def test_resume_accepts_a_default_written_out(toy_two, tmp_path: Path, write_study) -> None:
    """Plugin settings are compared as validated: `batch_size = 0` is lattice's default."""
    log = tmp_path / "solves.log"
    out = tmp_path / "s.h5"
    Study.from_file(toy_two(solver_extra=f'log_path = "{log}"'), out=out).run(progress=False)
    n_first = len(log.read_text().splitlines())
    explicit = toy_two(search='name = "lattice"\ndivisions = 4\nbatch_size = 0',
                       solver_extra=f'log_path = "{log}"\nmax_iter = 200')
    summary = Study.from_file(explicit, out=out, resume=True).run(progress=False)
    assert summary.n_new == 0 and summary.n_new_anchors == 0
    assert len(log.read_text().splitlines()) == n_first


def test_resume_accepts_a_file_written_before_a_plugin_gained_a_setting(toy_two, tmp_path: Path) -> None:
    """A file whose stored settings lack one the plugin has now (added since, at its default)
    is the same study; one stored with another value of that setting is not."""
    import json

    import h5py

    log = tmp_path / "solves.log"
    out = tmp_path / "s.h5"
    study = toy_two(solver_extra=f'log_path = "{log}"')
    Study.from_file(study, out=out).run(progress=False)
    n_first = len(log.read_text().splitlines())

    def rewrite_lattice(change) -> None:
        with h5py.File(out, "a") as h:
            plugins = json.loads(h.attrs["plugins"])
            for r in plugins:
                if r["name"] == "lattice":
                    change(r["params"])
            h.attrs["plugins"] = json.dumps(plugins)

    rewrite_lattice(lambda p: p.pop("batch_size"))  # as written before lattice had batch_size
    summary = Study.from_file(study, out=out, resume=True).run(progress=False)
    assert summary.n_new == 0 and len(log.read_text().splitlines()) == n_first
    rewrite_lattice(lambda p: p.update(batch_size=3))  # another value: another study
    with pytest.raises(StoreError, match=r"batch_size = 3 in the file, 0 now"):
        Study.from_file(study, out=out, resume=True).run(progress=False)


def test_resume_refusal_names_the_difference(toy_two, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    Study.from_file(toy_two(), out=out).run(progress=False)
    other = toy_two(search='name = "lattice"\ndivisions = 5')
    with pytest.raises(StoreError, match=r"different study than the one given \(searches plugin "
                                         r"'lattice': divisions = 4 in the file, 5 now\)"):
        Study.from_file(other, out=out, resume=True).run(progress=False)
    seed = toy_two().read_text().replace("seed = 3", "seed = 4")
    (tmp_path / "seed.toml").write_text(seed)
    with pytest.raises(StoreError, match=r"\(\[study\] differs\)"):
        Study.from_file(tmp_path / "seed.toml", out=out, resume=True).run(progress=False)


def _twin_study(toy_two, tmp_path: Path) -> tuple[Path, Path]:
    from paretogait.testing.toy import ToyPointModel

    percent = np.linspace(0, 100, 11)
    curve = ToyPointModel(dim=2).curve(np.array([0.25, 0.0]), percent)
    lines = ["quantity,unit,percent_gait_cycle,mean,sd"]
    for k in range(2):
        lines += [f"toy_x{k},1,{p:g},{curve[k, i]:.12g},0.1" for i, p in enumerate(percent)]
    ref = tmp_path / "twin.csv"
    ref.write_text("\n".join(lines) + "\n", encoding="utf-8")
    path = toy_two(
        search='name = "fixed"\nweights = [[0.25, 0.75], [0.5, 0.5]]',
        extra=f'[reference]\npath = "{ref}"\n[[reference.metrics]]\nname = "rms_sd"\n'
        f'quantities = ["toy_x0", "toy_x1"]\n',
    )
    return path, ref


def test_resume_refuses_a_changed_reference_file(toy_two, tmp_path: Path) -> None:
    import hashlib

    import h5py

    path, ref = _twin_study(toy_two, tmp_path)
    out = tmp_path / "s.h5"
    Study.from_file(path, out=out).run(progress=False)
    with h5py.File(out, "r") as f:
        assert f.attrs["reference_sha256"] == hashlib.sha256(ref.read_bytes()).hexdigest()
    # the same bytes: resumes
    assert Study.from_file(path, out=out, resume=True).run(progress=False).n_new == 0
    ref.write_text(ref.read_text().replace(",0.1\n", ",0.2\n"), encoding="utf-8")
    with pytest.raises(StoreError, match=r"was run against other reference data: .*twin\.csv "
                                         r"has changed since"):
        Study.from_file(path, out=out, resume=True).run(progress=False)
    assert open_study(out).n == 2 + 2  # untouched


def test_no_reference_stores_an_empty_digest(toy_two, tmp_path: Path) -> None:
    import h5py

    Study.from_file(toy_two(), out=tmp_path / "s.h5").run(progress=False)
    with h5py.File(tmp_path / "s.h5", "r") as f:
        assert f.attrs["reference_sha256"] == ""


# ------------------------------------------------------------------- summary
def test_summary_counts_search_and_anchor_evaluations_apart(toy_two, tmp_path: Path) -> None:
    out = tmp_path / "s.h5"
    summary = Study.from_file(toy_two(), out=out).run(progress=False)
    assert (summary.n_evaluations, summary.n_new, summary.n_failed) == (5, 5, 0)
    assert (summary.n_anchors, summary.n_new_anchors) == (2, 2)
    again = Study.from_file(toy_two(), out=out, resume=True).run(progress=False)
    assert (again.n_evaluations, again.n_new, again.n_anchors, again.n_new_anchors) == (5, 0, 2, 0)


# ---------------------------------------------------------------------- info
def test_solver_info_is_stored_for_every_evaluation(toy_two, tmp_path: Path) -> None:
    from paretogait.storage import StudyStore

    out = tmp_path / "s.h5"
    Study.from_file(toy_two(), out=out).run(progress=False)
    with StudyStore.open(out) as store:
        cols = store.read_columns()
        table = store.read_info_table()
        for row, eval_id in enumerate(cols["eval_id"]):
            x = store.read_solution(int(eval_id))["x"]
            info = store.read_info(int(eval_id))
            assert info == {"x_norm": pytest.approx(float(np.linalg.norm(x)))}
            assert table[int(eval_id)] == info
            assert store.read_result(row, cols).info == info
