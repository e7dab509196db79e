"""The HDF5 study store: round trips, refusals, schema versions, crash recovery, fronts."""

from __future__ import annotations

import json
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import paretogait
from paretogait import paths
from paretogait.errors import SchemaVersionError, StoreError
from paretogait.interfaces import Normalization
from paretogait.pareto import non_dominated
from paretogait.records import Evaluation, SolveResult, Trajectory
from paretogait.storage import FORMAT, SCHEMA_VERSION, StudyStore, open_study, read_study_text

STUDY_TEXT = '[study]\nname = "unit"\n# a comment, kept verbatim\n'
PLUGINS = [{"family": "searches", "name": "lattice", "version": "0.1.0", "params": {"divisions": 3}}]


def make_store(path: Path, *, n_obj: int = 2, metrics: tuple[str, ...] = ("rms", "peak")) -> StudyStore:
    return StudyStore.create(
        path,
        study_text=STUDY_TEXT,
        study_name="unit",
        objective_names=[f"J{i}" for i in range(n_obj)],
        metric_labels=list(metrics),
        plugins=PLUGINS,
        problem_token="tok123",
    )


def trajectory(n: int, offset: float, *, with_cycle: bool = True) -> Trajectory:
    t = np.linspace(0.0, 1.0, n)
    percent = np.linspace(0.0, 100.0, 11) if with_cycle else None
    return Trajectory(
        time=t,
        signals={"q": np.vstack([t + offset, 2 * t - offset]), "a": (t * offset)[None, :]},
        distance=1.5 + offset,
        labels={"q": ("hip", "knee"), "a": ("sol",), "curve": ("c0", "c1")},
        units={"q": "rad", "a": "1", "curve": "deg"},
        percent=percent,
        cycle={"curve": np.vstack([np.sin(percent / 10) + offset, np.cos(percent / 10)])}
        if with_cycle else {},
    )


def evaluations() -> list[Evaluation]:
    """A mix of rows: complete/failed, search/anchor, with and without ragged data."""
    return [
        Evaluation(  # full: trajectory with cycle, solution, F_norm
            eval_id=7, w=np.array([0.25, 0.75]), role="search", worker="h:1", seed=11,
            deviations=np.array([0.5, 1.5]),
            result=SolveResult(
                state="COMPLETE", F=np.array([1.0, 4.0]), F_norm=np.array([0.1, 0.4]),
                status="Solve_Succeeded", message="", iterations=12, wall_time=0.25,
                trajectory=trajectory(6, 0.5),
                solution={"X": np.arange(5.0), "lam": np.array([[1.0, 2.0], [3.0, 4.0]])},
            ),
        ),
        Evaluation(  # anchor, no trajectory, no solution, no F_norm
            eval_id=2, w=np.array([1.0, 0.0]), role="anchor", worker="h:2", seed=3,
            deviations=np.array([]),
            result=SolveResult(state="COMPLETE", F=np.array([0.0, 9.0]), status="ok",
                               iterations=3, wall_time=0.125),
        ),
        Evaluation(  # failed solve: data too
            eval_id=9, w=np.array([0.5, 0.5]), role="search", worker="h:1", seed=5,
            deviations=np.array([]),
            result=SolveResult.failed("IPOPT: Maximum_Iterations_Exceeded",
                                      status="Maximum_Iterations_Exceeded", wall_time=1.0,
                                      iterations=200),
        ),
        Evaluation(  # trajectory of another length, no cycle, other solution values
            eval_id=3, w=np.array([0.75, 0.25]), role="search", worker="h:2", seed=6,
            deviations=np.array([0.25, 2.5]),
            result=SolveResult(
                state="COMPLETE", F=np.array([2.0, 2.0]), F_norm=np.array([0.2, 0.2]),
                status="Solve_Succeeded", iterations=8, wall_time=0.5,
                trajectory=trajectory(3, -1.0, with_cycle=False),
                solution={"X": np.array([9.0, 8.0])},
            ),
        ),
        Evaluation(  # a trajectory that is not stored (store_trajectory=False below)
            eval_id=4, w=np.array([0.0, 1.0]), role="search", worker="h:3", seed=7,
            deviations=np.array([3.0, 0.1]),
            result=SolveResult(
                state="COMPLETE", F=np.array([5.0, 0.5]), F_norm=np.array([0.5, 0.05]),
                trajectory=trajectory(4, 2.0), solution={"X": np.array([1.0])},
            ),
        ),
    ]


def fill(path: Path) -> list[Evaluation]:
    evs = evaluations()
    with make_store(path) as store:
        for ev in evs:
            store.append(ev, store_trajectory=ev.eval_id != 4)
            assert store.n_committed == evs.index(ev) + 1
    return evs


def assert_trajectory_equal(got: Trajectory | None, want: Trajectory) -> None:
    assert got is not None
    np.testing.assert_array_equal(got.time, want.time)
    assert sorted(got.signals) == sorted(want.signals)
    for name in want.signals:
        np.testing.assert_array_equal(got.signals[name], want.signals[name])
    assert got.distance == want.distance
    if want.percent is None:
        assert got.percent is None
        assert got.cycle == {}
    else:
        np.testing.assert_array_equal(got.percent, want.percent)
        assert sorted(got.cycle) == sorted(want.cycle)
        for name in want.cycle:
            np.testing.assert_array_equal(got.cycle[name], want.cycle[name])
    used = set(want.signals) | set(want.cycle)
    assert got.labels == {k: v for k, v in want.labels.items() if k in used}
    assert got.units == {k: v for k, v in want.units.items() if k in used}


def assert_columns_equal(cols: dict[str, np.ndarray], evs: list[Evaluation]) -> None:
    n_obj = len(evs[0].w)
    assert list(cols["eval_id"]) == [ev.eval_id for ev in evs]
    assert list(cols["state"]) == [ev.state for ev in evs]
    assert list(cols["role"]) == [ev.role for ev in evs]
    assert list(cols["status"]) == [ev.result.status for ev in evs]
    assert list(cols["message"]) == [ev.result.message for ev in evs]
    assert list(cols["iterations"]) == [ev.result.iterations for ev in evs]
    assert list(cols["wall_time"]) == [ev.result.wall_time for ev in evs]
    assert list(cols["worker"]) == [ev.worker for ev in evs]
    assert list(cols["seed"]) == [ev.seed for ev in evs]
    np.testing.assert_array_equal(cols["w"], np.array([ev.w for ev in evs]))
    for k, ev in enumerate(evs):
        r = ev.result
        F = r.F if r.state == "COMPLETE" else np.full(n_obj, np.nan)
        Fn = r.F_norm if (r.state == "COMPLETE" and r.F_norm is not None) else np.full(n_obj, np.nan)
        np.testing.assert_array_equal(cols["F"][k], F)
        np.testing.assert_array_equal(cols["F_norm"][k], Fn)
        n_dev = cols["deviations"].shape[1]
        dev = ev.deviations if len(ev.deviations) else np.full(n_dev, np.nan)
        np.testing.assert_array_equal(cols["deviations"][k], dev)
        dist = r.trajectory.distance if r.trajectory is not None else np.nan
        np.testing.assert_array_equal(cols["distance"][k], dist)


# ---------------------------------------------------------------- round trip
def test_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    t0 = time.time()
    evs = fill(path)
    stored = open_study(path)
    assert stored.n == len(evs)
    assert_columns_equal(stored.columns, evs)
    stamps = stored.columns["timestamp"]
    assert np.all(np.diff(stamps) >= 0) and t0 - 1 <= stamps[0] <= time.time() + 1
    assert stored.objective_names == ["J0", "J1"]
    assert stored.metric_labels == ["rms", "peak"]
    np.testing.assert_array_equal(stored.rows("search"), [0, 2, 3, 4])
    np.testing.assert_array_equal(stored.rows("anchor"), [1])
    np.testing.assert_array_equal(stored.rows(), np.arange(5))
    a = stored.attrs
    assert a["format"] == FORMAT and int(a["schema_version"]) == SCHEMA_VERSION
    assert a["study_text"] == STUDY_TEXT
    assert a["study_name"] == "unit" and a["problem_token"] == "tok123"
    assert a["paretogait_version"] == paretogait.__version__
    assert a["h5py_version"] == h5py.__version__
    assert json.loads(a["plugins"]) == PLUGINS
    assert stored.normalization is None


def test_round_trip_ragged(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    evs = {ev.eval_id: ev for ev in fill(path)}
    with StudyStore.open(path, "r") as store:
        assert_trajectory_equal(store.read_trajectory(7), evs[7].result.trajectory)
        assert_trajectory_equal(store.read_trajectory(3), evs[3].result.trajectory)
        assert store.read_trajectory(2) is None  # none given
        assert store.read_trajectory(9) is None  # failed
        assert store.read_trajectory(4) is None  # given, not stored
        assert store.read_trajectory(12345) is None  # no such evaluation
        sol = store.read_solution(7)
        assert sorted(sol) == ["X", "lam"]
        np.testing.assert_array_equal(sol["X"], np.arange(5.0))
        np.testing.assert_array_equal(sol["lam"], [1.0, 2.0, 3.0, 4.0])  # stored flat
        np.testing.assert_array_equal(store.read_solution(3)["X"], [9.0, 8.0])
        # the solution is stored even when the trajectory is not
        np.testing.assert_array_equal(store.read_solution(4)["X"], [1.0])
        assert store.read_solution(2) == {}
        assert store.read_solution(9) == {}


def test_read_result(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    evs = fill(path)
    with StudyStore.open(path, "r") as store:
        cols = store.read_columns()
        for row, ev in enumerate(evs):
            res = store.read_result(row, cols)
            assert res.state == ev.state
            assert (res.status, res.message, res.iterations, res.wall_time) == (
                ev.result.status, ev.result.message, ev.result.iterations, ev.result.wall_time
            )
            assert res.trajectory is None
            assert sorted(res.solution) == sorted(ev.result.solution)
            if ev.state == "COMPLETE":
                np.testing.assert_array_equal(res.F, ev.result.F)
            else:
                assert res.F.size == 0 and res.F_norm is None
        np.testing.assert_array_equal(store.read_result(0).solution["X"], np.arange(5.0))


def test_read_columns_subset(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    fill(path)
    with StudyStore.open(path) as store:
        cols = store.read_columns(["eval_id", "state"])
    assert sorted(cols) == ["eval_id", "state"]
    assert list(cols["state"]) == ["COMPLETE", "COMPLETE", "FAIL", "COMPLETE", "COMPLETE"]


def test_no_metrics_gives_zero_width_deviations(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    with make_store(path, metrics=()) as store:
        for k in range(3):
            store.append(Evaluation(
                eval_id=k, w=np.array([1 - k / 2, k / 2]), deviations=np.array([]),
                result=SolveResult(state="COMPLETE", F=np.array([k, 2.0 - k])),
            ))
    stored = open_study(path)
    assert stored.columns["deviations"].shape == (3, 0)
    assert stored.metric_labels == []
    assert stored.pareto_deviation.size == 0
    np.testing.assert_array_equal(stored.pareto_objective, [0, 1, 2])


def test_normalization_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    with make_store(path) as store:
        store.write_normalization(Normalization(np.array([0.0, 1.0]), np.array([2.0, 3.0])), kind="anchors")
        # written twice: the second one replaces the first
        store.write_normalization(Normalization(np.array([0.5, 1.5]), np.array([2.5, 3.5])), kind="fixed")
    norm = open_study(path).normalization
    assert norm is not None
    np.testing.assert_array_equal(norm.utopia, [0.5, 1.5])
    np.testing.assert_array_equal(norm.nadir, [2.5, 3.5])
    with h5py.File(path, "r") as h5:
        assert h5["normalization"].attrs["kind"] == "fixed"


def test_append_read_only_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    evs = fill(path)
    with StudyStore.open(path, "r") as store, pytest.raises(StoreError, match="read-only"):
        store.append(evs[0])
    assert open_study(path).n == len(evs)


def test_channel_mismatch_is_refused_and_leaves_the_store_usable(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    evs = evaluations()
    with make_store(path) as store:
        store.append(evs[0])
        bad = evaluations()[3]
        bad.eval_id = 50
        assert bad.result.trajectory is not None
        bad.result.trajectory.signals["q"] = np.zeros((3, 3))  # 3 channels; 2 in the file
        with pytest.raises(StoreError, match="'trajectory/q' has 2 channels in the file and 3 now"):
            store.append(bad)
        assert store.n_committed == 1
        store.append(evs[3])
    with StudyStore.open(path) as store:
        assert list(store.read_columns(["eval_id"])["eval_id"]) == [7, 3]
        assert_trajectory_equal(store.read_trajectory(3), evs[3].result.trajectory)
        assert_trajectory_equal(store.read_trajectory(7), evs[0].result.trajectory)
        assert store.read_trajectory(50) is None


# ------------------------------------------------------------------ refusals
def test_create_refuses_an_existing_file(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    fill(path)
    before = path.read_bytes()
    with pytest.raises(StoreError, match="already exists"):
        make_store(path)
    assert path.read_bytes() == before
    other = tmp_path / "empty.h5"
    other.write_bytes(b"")
    with pytest.raises(StoreError, match="already exists"):
        make_store(other)


def test_create_makes_parent_folders(tmp_path: Path) -> None:
    path = tmp_path / "a" / "b" / "s.h5"
    make_store(path).close()
    assert open_study(path).n == 0


def test_empty_study_reads(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    make_store(path).close()
    stored = open_study(path)
    assert stored.n == 0
    assert stored.columns["w"].shape == (0, 2)
    assert stored.pareto_objective.size == 0


@pytest.mark.parametrize("mode", ["r", "a"])
def test_open_missing_file(tmp_path: Path, mode: str) -> None:
    with pytest.raises(StoreError, match="study file not found"):
        StudyStore.open(tmp_path / "nope.h5", mode)
    assert not (tmp_path / "nope.h5").exists()


@pytest.mark.parametrize("mode", ["r", "a"])
def test_open_non_hdf5_file(tmp_path: Path, mode: str) -> None:
    path = tmp_path / "notes.h5"
    path.write_text("just some text\n", encoding="utf-8")
    with pytest.raises(StoreError) as info:
        StudyStore.open(path, mode)
    msg = str(info.value)
    assert str(path) in msg and "not a paretogait study" in msg and "not a readable HDF5 file" in msg
    assert not isinstance(info.value, SchemaVersionError)
    assert path.read_text(encoding="utf-8") == "just some text\n"


@pytest.mark.parametrize("mode", ["r", "a"])
def test_open_hdf5_that_is_not_a_study(tmp_path: Path, mode: str) -> None:
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as h5:
        h5.create_dataset("x", data=np.arange(3))
    with pytest.raises(StoreError) as info:
        StudyStore.open(path, mode)
    msg = str(info.value)
    assert msg == (f"{path} is an HDF5 file but not a paretogait study "
                   f"(no format = 'paretogait-study' attribute)")
    # the file was closed (h5py refuses to truncate a file that is still open) and kept
    with h5py.File(path, "r") as h5:
        np.testing.assert_array_equal(h5["x"][:], np.arange(3))
    h5py.File(path, "w").close()


@pytest.mark.parametrize("mode", ["w", "w-", "x"])
def test_open_rejects_a_creating_mode_and_keeps_the_study(tmp_path: Path, mode: str) -> None:
    """``open`` is for existing studies ("r" or "a"); a mode that creates or truncates
    the file must be refused before h5py sees it, never destroy the study."""
    path = tmp_path / "s.h5"
    evs = fill(path)
    with pytest.raises((StoreError, ValueError), match="mode"):
        StudyStore.open(path, mode)
    assert open_study(path).n == len(evs)


def test_open_study_with_a_missing_group(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    fill(path)
    with h5py.File(path, "a") as h5:
        del h5["pareto"]
    with pytest.raises(StoreError, match="group /pareto is missing"):
        StudyStore.open(path)


def _set_schema(path: Path, version: int) -> None:
    with h5py.File(path, "a") as h5:
        h5.attrs["schema_version"] = version


@pytest.mark.parametrize("mode", ["r", "a"])
def test_newer_schema_says_upgrade(tmp_path: Path, mode: str) -> None:
    path = tmp_path / "s.h5"
    fill(path)
    _set_schema(path, SCHEMA_VERSION + 1)
    with pytest.raises(SchemaVersionError) as info:
        StudyStore.open(path, mode)
    msg = str(info.value)
    assert f"uses storage schema {SCHEMA_VERSION + 1}" in msg
    assert f"reads schema {SCHEMA_VERSION}" in msg
    assert "upgrade paretogait (pip install -U paretogait)" in msg
    assert isinstance(info.value, StoreError)


@pytest.mark.parametrize("mode", ["r", "a"])
def test_older_schema_says_export(tmp_path: Path, mode: str) -> None:
    path = tmp_path / "s.h5"
    fill(path)
    _set_schema(path, SCHEMA_VERSION - 1)
    with pytest.raises(SchemaVersionError) as info:
        StudyStore.open(path, mode)
    msg = str(info.value)
    assert f"uses storage schema {SCHEMA_VERSION - 1}" in msg
    assert f"`paretogait study export {path} --toml study.toml`" in msg
    assert "upgrade" not in msg
    # the study text can still be recovered, as the message says
    assert read_study_text(path) == STUDY_TEXT


# ------------------------------------------------------------ crash recovery
def _half_write(path: Path) -> None:
    """Grow every column and ragged dataset as an interrupted append would, no commit."""
    with h5py.File(path, "a") as h5:
        ev = h5["evaluations"]
        for ds in ev.values():
            ds.resize(ds.shape[0] + 1, axis=0)
            if ds.dtype.kind in "fi":
                ds[-1] = 99
            else:
                ds[-1] = "garbage"
        idx = h5["ragged_index"]
        for name, ds in idx.items():
            ds.resize(ds.shape[0] + 2, axis=0)
            ds[-2:] = ["trajectory/q", "trajectory/q"] if name == "name" else [7, 7]
        h5["ragged"].visititems(
            lambda name, obj: obj.resize(obj.shape[1] + 3, axis=1) if hasattr(obj, "shape") else None
        )
        # a ragged array created for the first time by the interrupted append
        h5["ragged"].create_dataset("trajectory/new", shape=(2, 4), maxshape=(2, None),
                                    dtype="f8", chunks=(2, 16), data=np.ones((2, 4)))


def _shapes(path: Path) -> dict[str, tuple[int, ...]]:
    out: dict[str, tuple[int, ...]] = {}
    with h5py.File(path, "r") as h5:
        h5.visititems(lambda name, obj: out.__setitem__(name, obj.shape) if hasattr(obj, "shape") else None)
    return out


def test_half_written_append_is_truncated_on_open_for_append(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    evs = fill(path)
    committed = _shapes(path)
    before = open_study(path)
    _half_write(path)
    assert _shapes(path)["evaluations/eval_id"] == (len(evs) + 1,)

    # readers see only the committed rows, even before any repair
    with StudyStore.open(path, "r") as store:
        assert store.n_committed == len(evs)
        assert_columns_equal(store.read_columns(), evs)
        assert_trajectory_equal(store.read_trajectory(7), evs[0].result.trajectory)

    with StudyStore.open(path, "a") as store:
        assert store.n_committed == len(evs)
    after = _shapes(path)
    for name, shape in committed.items():
        assert after[name] == shape, name
    assert after["ragged/trajectory/new"] == (2, 0)

    stored = open_study(path)
    assert_columns_equal(stored.columns, evs)
    assert stored.columns["timestamp"].tolist() == before.columns["timestamp"].tolist()
    np.testing.assert_array_equal(stored.pareto_objective, before.pareto_objective)
    with StudyStore.open(path, "r") as store:
        by_id = {ev.eval_id: ev for ev in evs}
        assert_trajectory_equal(store.read_trajectory(7), by_id[7].result.trajectory)
        assert_trajectory_equal(store.read_trajectory(3), by_id[3].result.trajectory)
        np.testing.assert_array_equal(store.read_solution(7)["X"], np.arange(5.0))


def test_append_after_recovery(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    evs = fill(path)
    _half_write(path)
    extra = evaluations()[0]
    extra.eval_id = 100
    extra.result.trajectory = trajectory(5, 7.0)
    extra.result.trajectory.signals["new"] = np.full((2, 5), 4.0)
    extra.result.solution = {"X": np.array([-1.0, -2.0])}
    with StudyStore.open(path, "a") as store:
        store.append(extra)
        assert store.n_committed == len(evs) + 1
    stored = open_study(path)
    assert_columns_equal(stored.columns, evs + [extra])
    with StudyStore.open(path, "r") as store:
        got = store.read_trajectory(100)
        assert_trajectory_equal(got, extra.result.trajectory)
        np.testing.assert_array_equal(store.read_solution(100)["X"], [-1.0, -2.0])
        assert_trajectory_equal(store.read_trajectory(7), evs[0].result.trajectory)
        np.testing.assert_array_equal(store.read_solution(7)["X"], np.arange(5.0))
    # the ragged arrays hold exactly the committed pieces: nothing of the half write is left
    with h5py.File(path, "r") as h5:
        assert h5["ragged/trajectory/q"].shape[1] == 6 + 3 + 5
        assert h5["ragged/trajectory/new"].shape[1] == 5
        assert h5["ragged_index/eval_id"].shape[0] == h5["ragged_index"].attrs["n_committed"]


def test_read_mode_does_not_repair(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    evs = fill(path)
    _half_write(path)
    with StudyStore.open(path, "r") as store:
        assert store.n_committed == len(evs)
    assert _shapes(path)["evaluations/eval_id"] == (len(evs) + 1,)


# -------------------------------------------------------------------- fronts
def test_pareto_sets_are_non_dominated_complete_search_rows(tmp_path: Path) -> None:
    rng = np.random.default_rng(42)
    path = tmp_path / "s.h5"
    with make_store(path, n_obj=3, metrics=("d0", "d1")) as store:
        for k in range(60):
            role = "anchor" if k < 3 else "search"
            failed = k >= 3 and rng.random() < 0.2
            if role == "anchor":
                F = np.zeros(3)  # would dominate every search row
                dev = np.zeros(2)
            else:
                F = rng.integers(1, 5, size=3).astype(float)
                dev = rng.integers(1, 5, size=2).astype(float)
            result = (SolveResult.failed("boom") if failed
                      else SolveResult(state="COMPLETE", F=F))
            store.append(Evaluation(eval_id=1000 + k, w=np.full(3, 1 / 3), result=result,
                                    deviations=np.array([]) if failed else dev, role=role))
            stored = store.read()
            cols = stored.columns
            ok = np.flatnonzero((cols["state"] == "COMPLETE") & (cols["role"] == "search"))
            want_obj = cols["eval_id"][ok[non_dominated(cols["F"][ok])]] if ok.size else []
            want_dev = cols["eval_id"][ok[non_dominated(cols["deviations"][ok])]] if ok.size else []
            np.testing.assert_array_equal(stored.pareto_objective, want_obj)
            np.testing.assert_array_equal(stored.pareto_deviation, want_dev)
    stored = open_study(path)
    front = set(stored.pareto_objective.tolist())
    assert front and not front & {1000, 1001, 1002}  # anchors never
    failed_ids = set(stored.columns["eval_id"][stored.columns["state"] == "FAIL"].tolist())
    assert failed_ids and not (front | set(stored.pareto_deviation.tolist())) & failed_ids
    # a brute-force check that the front is right, independent of non_dominated
    cols = stored.columns
    ok = (cols["state"] == "COMPLETE") & (cols["role"] == "search")
    F = cols["F"][ok]
    ids = cols["eval_id"][ok]
    brute = [int(i) for i, f in zip(ids, F)
             if not any(np.all(g <= f) and np.any(g < f) for g in F)]
    assert sorted(front) == brute


def test_quickstart_study_front(tmp_path: Path) -> None:
    """The runner's file: the stored front is the non-dominated set of its search rows."""
    text = (paths.project_root() / "studies" / "quickstart.toml").read_text(encoding="utf-8")
    text = text.replace('kind = "process"', 'kind = "serial"').replace("divisions = 6", "divisions = 3")
    study_file = tmp_path / "quick.toml"
    study_file.write_text(text, encoding="utf-8")
    out = tmp_path / "quick.h5"
    paretogait.Study.from_file(study_file, out=out).run(progress=False)
    stored = open_study(out)
    cols = stored.columns
    search = stored.rows("search")
    assert len(search) == 10  # binom(3 + 2, 2)
    assert np.all(cols["state"][search] == "COMPLETE")
    ok = search[cols["state"][search] == "COMPLETE"]
    np.testing.assert_array_equal(stored.pareto_objective,
                                  cols["eval_id"][ok[non_dominated(cols["F"][ok])]])
    assert read_study_text(out) == text
    with StudyStore.open(out) as store:
        traj = store.read_trajectory(int(cols["eval_id"][search[0]]))
    assert traj is not None and "x" in traj.signals and "curve" in traj.cycle


# ------------------------------------------------------------ read_study_text
def test_read_study_text(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    make_store(path).close()
    assert read_study_text(path) == STUDY_TEXT
    _set_schema(path, SCHEMA_VERSION + 5)  # works across schema versions
    assert read_study_text(path) == STUDY_TEXT


def test_read_study_text_errors(tmp_path: Path) -> None:
    with pytest.raises(StoreError, match="study file not found"):
        read_study_text(tmp_path / "nope.h5")
    text_file = tmp_path / "t.h5"
    text_file.write_text("hello", encoding="utf-8")
    with pytest.raises(StoreError, match="not a readable HDF5 file"):
        read_study_text(text_file)
    other = tmp_path / "o.h5"
    with h5py.File(other, "w") as h5:
        h5.attrs["format"] = FORMAT  # right format, but no study text
    with pytest.raises(StoreError, match="is an HDF5 file but not a paretogait study"):
        read_study_text(other)


# ------------------------------------------------- kill between the commits
def test_kill_between_the_two_commits_leaves_no_orphan_index_rows(tmp_path: Path) -> None:
    """A kill after /ragged_index's n_committed and before /evaluations': the index rows
    of the uncommitted evaluation must not be taken for a later evaluation's data."""
    path = tmp_path / "s.h5"
    evs = fill(path)
    orphan = evaluations()[0]
    orphan.eval_id = 10  # the next id; a resumed runner hands it out again
    orphan.result.trajectory.signals["extra"] = np.ones((1, 6))  # type: ignore[union-attr]
    with StudyStore.open(path, "a") as store:
        store.append(orphan)
    with h5py.File(path, "a") as h5:  # undo only the last commit step
        h5["evaluations"].attrs["n_committed"] = len(evs)
    with StudyStore.open(path, "r") as store:  # readers ignore the orphan rows already
        assert store.read_trajectory(10) is None and store.read_solution(10) == {}
    reuse = Evaluation(eval_id=10, w=np.array([0.5, 0.5]), deviations=np.array([1.0, 1.0]),
                       result=SolveResult(state="COMPLETE", F=np.array([1.0, 1.0]),
                                          solution={"Y": np.array([3.0])}))
    with StudyStore.open(path, "a") as store:
        store.append(reuse)
    with StudyStore.open(path, "r") as store:
        assert store.read_trajectory(10) is None
        assert store.read_solution(10) == {"Y": np.array([3.0])}
        assert store.read_info(10) == {}
        assert_trajectory_equal(store.read_trajectory(7), evs[0].result.trajectory)
    with h5py.File(path, "r") as h5:
        idx = h5["ragged_index"]
        assert idx["eval_id"].shape[0] == idx.attrs["n_committed"]
        assert list(idx["eval_id"][:]).count(10) == 1  # only solution/Y
        # the orphan's ragged columns are gone too
        assert h5["ragged/trajectory/q"].shape[1] == 6 + 3
        assert h5["ragged/trajectory/extra"].shape[1] == 0


def test_ragged_attributes_are_fixed_length_strings(tmp_path: Path) -> None:
    """labels/unit are written mid-run: no variable-length strings (global heap)."""
    path = tmp_path / "s.h5"
    evs = fill(path)
    seen = 0
    with h5py.File(path, "r") as h5:
        for name in ("trajectory/q", "trajectory/time", "cycle/curve", "cycle/percent"):
            ds = h5["ragged"][name]
            for attr in ("labels", "unit"):
                if attr in ds.attrs:
                    info = h5py.check_string_dtype(ds.attrs.get_id(attr).dtype)
                    assert info is not None and info.length is not None, (name, attr)
                    assert info.encoding == "utf-8"
                    seen += 1
    assert seen == 6  # q: labels, unit; time: unit; curve: labels, unit; percent: unit
    with StudyStore.open(path) as store:  # and they read back as text
        assert_trajectory_equal(store.read_trajectory(7), evs[0].result.trajectory)


def test_non_ascii_labels_and_empty_unit_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    ev = evaluations()[3]
    assert ev.result.trajectory is not None
    ev.result.trajectory.labels["q"] = ("hanche", "genou é")
    ev.result.trajectory.units["a"] = ""
    with make_store(path) as store:
        store.append(ev)
    with StudyStore.open(path) as store:
        traj = store.read_trajectory(ev.eval_id)
    assert traj is not None
    assert traj.labels["q"] == ("hanche", "genou é") and traj.units["a"] == ""


# ---------------------------------------------------------------------- info
def test_info_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    evs = evaluations()
    evs[0].result.info = {"stance_fraction": 0.6, "max_penetration": 1.25e-4,
                          "peak_vertical_grf_bw": 1.2}
    evs[2].result.info = {"stance_fraction": float("nan")}  # a failed solve may report too
    evs[3].result.info = {"peak_vertical_grf_bw": 1}  # an int is stored as a float
    with make_store(path) as store:
        for ev in evs:
            store.append(ev)
    with StudyStore.open(path) as store:
        assert store.read_info(7) == evs[0].result.info
        got = store.read_info(9)
        assert list(got) == ["stance_fraction"] and np.isnan(got["stance_fraction"])
        assert store.read_info(3) == {"peak_vertical_grf_bw": 1.0}
        assert store.read_info(2) == {} and store.read_info(4) == {} and store.read_info(555) == {}
        table = store.read_info_table()
        assert sorted(table) == [3, 7, 9] and table[7] == evs[0].result.info
        cols = store.read_columns()
        assert store.read_result(0, cols).info == evs[0].result.info
        # info pieces are not trajectory signals
        assert_trajectory_equal(store.read_trajectory(7), evs[0].result.trajectory)


@pytest.mark.parametrize("info,msg", [({"a/b": 1.0}, "key 'a/b' cannot be stored"),
                                      ({"": 1.0}, "key '' cannot be stored"),
                                      ({"ok": "high"}, r"info\['ok'\] must be a number")])
def test_bad_info_is_refused_before_anything_is_written(tmp_path: Path, info, msg) -> None:
    path = tmp_path / "s.h5"
    evs = evaluations()
    with make_store(path) as store:
        store.append(evs[0])
        before = _shapes_of(store)
        evs[3].result.info = info
        with pytest.raises(StoreError, match=msg):
            store.append(evs[3])
        assert _shapes_of(store) == before
        assert store.n_committed == 1


def _shapes_of(store: StudyStore) -> dict[str, tuple[int, ...]]:
    out: dict[str, tuple[int, ...]] = {}
    store.h5.visititems(lambda n, o: out.__setitem__(n, o.shape) if hasattr(o, "shape") else None)
    return out


# ------------------------------------------------ a study being written
_HOLD = """
import sys, time
import h5py
f = h5py.File(sys.argv[1], "a")
print("open", flush=True)
time.sleep(120)
"""


@pytest.fixture
def held_open(monkeypatch: pytest.MonkeyPatch):
    """Hold a file open for writing in another process (as a running study does)."""
    import subprocess
    import sys

    monkeypatch.delenv("HDF5_USE_FILE_LOCKING", raising=False)
    procs = []

    def _hold(path: Path) -> None:
        proc = subprocess.Popen([sys.executable, "-c", _HOLD, str(path)], stdout=subprocess.PIPE,
                                text=True)
        procs.append(proc)
        assert proc.stdout is not None and proc.stdout.readline().strip() == "open"

    yield _hold
    for proc in procs:
        proc.kill()
        proc.wait()


def test_reading_a_study_another_process_writes(tmp_path: Path, held_open) -> None:
    path = tmp_path / "s.h5"
    evs = fill(path)
    held_open(path)
    with pytest.raises(OSError, match="lock"):  # what h5py does on its own
        h5py.File(path, "r")
    stored = open_study(path)
    assert stored.being_written and stored.n == len(evs)
    assert_columns_equal(stored.columns, evs)
    assert read_study_text(path) == STUDY_TEXT
    with pytest.raises(StoreError, match=r"is being written by another process \(is its study "
                                         r"still running\?\)"):
        StudyStore.open(path, "a")


def test_a_study_nobody_writes_is_not_marked_being_written(tmp_path: Path) -> None:
    path = tmp_path / "s.h5"
    fill(path)
    assert not open_study(path).being_written
