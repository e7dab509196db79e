"""Storage at study scale: the Pareto fronts kept on append, ragged data read in bulk."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paretogait.pareto import non_dominated
from paretogait.records import Evaluation, SolveResult
from paretogait.storage import StudyStore, open_study


def _make(path: Path) -> StudyStore:
    return StudyStore.create(path, study_text="", study_name="scale", objective_names=["a", "b"],
                             metric_labels=["d1", "d2", "d3"], plugins=[], problem_token="t")


def _ev(i: int, rng: np.random.Generator, fail: bool = False, role: str = "search") -> Evaluation:
    F = rng.uniform(0, 1, 2)
    if fail:
        res = SolveResult.failed("nope", status="x")
        dev = np.full(3, np.nan)
    else:
        res = SolveResult("COMPLETE", F, F_norm=F, solution={"X": np.full(3, float(i))},
                          info={"k": float(i)})
        dev = np.round(rng.uniform(0, 1, 3), 1)  # ties and duplicates on purpose
    w = rng.dirichlet(np.ones(2))
    return Evaluation(i, w, res, dev, role)


def test_fronts_kept_on_append_equal_a_recomputation(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    path = tmp_path / "s.h5"
    with _make(path) as store:
        for i in range(300):
            store.append(_ev(i, rng, fail=i % 17 == 0, role="anchor" if i < 3 else "search"))
    st = open_study(path)
    cols = st.columns
    ok = np.flatnonzero((cols["state"] == "COMPLETE") & (cols["role"] == "search"))
    np.testing.assert_array_equal(st.pareto_objective,
                                  cols["eval_id"][ok[non_dominated(cols["F"][ok])]])
    np.testing.assert_array_equal(st.pareto_deviation,
                                  cols["eval_id"][ok[non_dominated(cols["deviations"][ok])]])
    assert len(st.pareto_deviation) > 5
    # and reopened for appending (recomputed), then appended to again
    with StudyStore.open(path, "a") as store:
        for i in range(300, 340):
            store.append(_ev(i, rng))
    st = open_study(path)
    cols = st.columns
    ok = np.flatnonzero((cols["state"] == "COMPLETE") & (cols["role"] == "search"))
    np.testing.assert_array_equal(st.pareto_deviation,
                                  cols["eval_id"][ok[non_dominated(cols["deviations"][ok])]])


def test_bulk_reads_match_per_evaluation_reads(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    path = tmp_path / "s.h5"
    with _make(path) as store:
        for i in range(50):
            store.append(_ev(i, rng, fail=i % 7 == 0))
        # the in-memory index, updated on append, agrees with a fresh bulk read
        live = {e: store.read_solution(e) for e in range(50)}
    with StudyStore.open(path, "r") as store:
        sols = store.read_solutions()
        info = store.read_info_table()
        for e in range(50):
            one = store.read_solution(e)
            assert set(one) == set(sols.get(e, {})) == set(live[e])
            for k in one:
                np.testing.assert_array_equal(one[k], sols[e][k])
                np.testing.assert_array_equal(one[k], live[e][k])
            assert store.has_solution(e) == (e % 7 != 0)
            assert info.get(e, {}) == store.read_info(e)
