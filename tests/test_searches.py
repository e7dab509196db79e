"""The upper-level searches: stop criteria, bad input, and whole studies on the toy twin."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from paretogait import Study, open_study, registry
from paretogait.errors import InputError
from paretogait.storage import StudyStore
from paretogait.testing.toy import twin_point

ROOT = Path(__file__).resolve().parents[1]
QUICKSTART = (ROOT / "studies" / "quickstart.toml").read_text(encoding="utf-8")
W_TWIN = np.array([1, 2, 3]) / 6


def _search(name: str, **params: object):
    return registry.create("searches", name, params, where="search")


def _drive(search, f, n_obj: int = 3, seed: int = 0, max_rounds: int = 500,
           labels: tuple[str, ...] = ()):
    search.start(n_obj, seed, fit_labels=labels)
    return _drive_on(search, f, max_rounds)


def _bowl(center):
    c = np.asarray(center, dtype=float)
    return lambda w: [float(np.abs(w - c).sum())]


# ------------------------------------------------------------ pattern search
def test_pattern_search_polls_e_i_minus_e_j_as_one_batch() -> None:
    s = _search("pattern_search", initial_weights=[0.25, 0.25, 0.25, 0.25], initial_mesh=0.125)
    s.start(4, 0)
    W = s.ask()
    # the start point and its 12 poll points x + 0.125 (e_i - e_j)
    assert len(W) == 13
    np.testing.assert_allclose(W[0], 0.25)
    steps = W[1:] - 0.25
    for d in steps:
        assert sorted(np.round(d, 12).tolist()) == [-0.125, 0.0, 0.0, 0.125]


def test_pattern_search_finds_the_minimum_and_stops_on_mesh_size() -> None:
    s = _search("pattern_search", max_evaluations=1000, function_tol=0.0, mesh_tol=1e-3)
    asked = _drive(s, _bowl([0.1, 0.2, 0.3, 0.4]), n_obj=4)
    assert s.stop_reason_ == "mesh_size"
    assert s.mesh_ < 1e-3
    assert np.abs(s.x_ - [0.1, 0.2, 0.3, 0.4]).sum() < 0.01
    # no weight vector asked twice
    keys = {tuple(np.round(w, 12)) for w in asked}
    assert len(keys) == len(asked)


def test_pattern_search_stops_on_function_tolerance() -> None:
    s = _search("pattern_search", max_evaluations=1000, function_tol=0.5, mesh_tol=1e-6)
    _drive(s, _bowl([0.1, 0.2, 0.3, 0.4]), n_obj=4)
    assert s.stop_reason_ == "function_tol"


def test_pattern_search_stops_on_its_budget() -> None:
    s = _search("pattern_search", max_evaluations=20, function_tol=0.0, mesh_tol=1e-9)
    asked = _drive(s, _bowl([0.1, 0.2, 0.3, 0.4]), n_obj=4)
    assert s.stop_reason_ == "budget"
    assert len(asked) == 20


def test_pattern_search_reaches_the_boundary() -> None:
    s = _search("pattern_search", max_evaluations=2000, function_tol=0.0, mesh_tol=1e-4)
    _drive(s, _bowl([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(s.x_, [0, 0, 1], atol=1e-3)


def test_pattern_search_step_on_a_lattice_leaves_a_local_basin() -> None:
    """search_lattice: the lattice is asked once with the start point, and the poll starts from its best.

    Two basins: a local one at the start (equal weights, value 0.3) and the global one at b (value 0); from
    the start every poll point within 0.125 is worse, so plain GPS stays, and the search step does not."""
    b = np.array([0.0, 0.875, 0.125, 0.0])

    def f(w):
        return [min(0.3 + float(np.abs(w - 0.25).sum()), float(np.abs(w - b).sum()))]

    plain = _search("pattern_search", max_evaluations=300, function_tol=0.0)
    _drive(plain, f, n_obj=4)
    np.testing.assert_allclose(plain.x_, 0.25)
    stepped = _search("pattern_search", max_evaluations=300, function_tol=0.0, search_lattice=8)
    stepped.start(4, 0)
    first = stepped.ask()
    assert len(first) == 165  # the 165 lattice points; the start (0.25 = 2/8) is one of them, asked once
    np.testing.assert_allclose(first[0], 0.25)
    stepped.tell(first, np.array([f(w) for w in first]))
    np.testing.assert_allclose(stepped.x_, b)  # the poll starts from the lattice's best
    assert stepped.mesh_ == 0.125
    asked = np.concatenate([first, _drive_on(stepped, f)])
    np.testing.assert_allclose(stepped.x_, b, atol=1e-12)
    assert stepped.stop_reason_ == "mesh_size"
    assert len({tuple(np.round(w, 12)) for w in asked}) == len(asked)
    with pytest.raises(InputError, match="search_lattice = 8 asks 165 weight vectors on 4 objectives, more than "
                                         "max_evaluations"):
        _search("pattern_search", max_evaluations=100, search_lattice=8).start(4, 0)


def _drive_on(search, f, max_rounds: int = 500) -> np.ndarray:
    """Ask and tell a started search until it stops; every weight vector asked."""
    asked = []
    for _ in range(max_rounds):
        W = search.ask()
        if len(W) == 0:
            return np.concatenate(asked) if asked else np.zeros((0, search.n_obj_))
        asked.append(W)
        search.tell(W, np.array([f(w) for w in W]).reshape(len(W), -1))
    raise AssertionError("search did not stop")


# -------------------------------------------------------------------- CMA-ES
def test_cmaes_asks_popsize_batches_and_stops_on_budget() -> None:
    s = _search("cmaes", popsize=5, max_evaluations=23, tol_fun=0.0, tol_x=0.0)
    asked = _drive(s, _bowl([0.1, 0.2, 0.3, 0.4]), n_obj=4)
    assert s.stop_reason_ == "budget"
    assert len(asked) == 20  # four generations; a fifth would exceed 23


def test_cmaes_stops_on_tol_fun() -> None:
    s = _search("cmaes", popsize=4, max_evaluations=1000, tol_fun=1e-3, tol_x=0.0)
    _drive(s, lambda w: [1.0], n_obj=3)
    assert s.stop_reason_ == "tolfun"


def test_cmaes_stops_on_tol_x_near_the_minimum() -> None:
    s = _search("cmaes", popsize=6, max_evaluations=5000, tol_fun=0.0, tol_x=1e-2)
    target = np.array([0.1, 0.2, 0.3, 0.4])
    asked = _drive(s, lambda w: [float(np.sum((w - target) ** 2))], n_obj=4)
    assert s.stop_reason_ == "tolx"
    assert np.abs(asked[-6:].mean(axis=0) - target).sum() < 0.05



def test_cmaes_asks_its_start_point_first_and_keeps_logits_in_bounds() -> None:
    s = _search("cmaes", popsize=4, max_evaluations=41, initial_weights=[0.4, 0.3, 0.2, 0.1],
                ask_start=True, logit_bound=1.0, tol_fun=0.0, tol_x=0.0)
    told = []
    asked = _drive(s, lambda w: told.append(w.copy()) or [float(np.abs(w - 0.01).sum())], n_obj=4)
    np.testing.assert_allclose(asked[0], [0.4, 0.3, 0.2, 0.1])
    assert s.start_f_ == pytest.approx(np.abs(np.array([0.4, 0.3, 0.2, 0.1]) - 0.01).sum())
    # the start point and ten generations of four: 41 asked, the budget
    assert len(asked) == 41 and s.stop_reason_ == "budget"
    # the minimum (a vertex) lies outside the bounds: every logit stays in [-1, 1],
    # so no weight is below exp(-2) times another
    z = np.log(asked)
    z -= z.mean(axis=1, keepdims=True)
    spread = z.max(axis=1) - z.min(axis=1)
    assert spread.max() <= 2.0 + 1e-9 and spread.max() > 1.5


def test_cmaes_start_point_outside_the_logit_bound_is_an_input_error() -> None:
    s = _search("cmaes", initial_weights=[0.97, 0.01, 0.01, 0.01], logit_bound=1.0)
    with pytest.raises(InputError, match="outside logit_bound"):
        s.start(4, 0)


# ------------------------------------------------------------------- NSGA-II
def test_nsga2_front_and_failed_evaluations_as_infeasible() -> None:
    s = _search("nsga2", pop_size=8, max_evaluations=80)
    rng_fail = {}

    def two_terms(w):
        k = tuple(np.round(w, 12))
        fail = rng_fail.setdefault(k, w[0] > 0.8)
        return [1e3, 1e3] if fail else [float(np.sum((w - [1, 0, 0]) ** 2)),
                                          float(np.sum((w - [0, 1, 0]) ** 2))]

    s.start(3, 0, fit_labels=["dev_a", "dev_b"])
    asked = []
    while len(W := s.ask()):
        fit = np.array([two_terms(w) for w in W])
        s.tell(W, fit, failed=fit[:, 0] >= 1e3)
        asked.append(W)
    assert s.stop_reason_ == "budget"
    assert sum(len(W) for W in asked) == 80
    opt = s.algorithm_.opt
    assert len(opt) >= 5
    # the survivors are all feasible (the failed ones are constraint-dominated)
    assert np.all(opt.get("G") < 0)


def test_nsga2_needs_two_deviation_terms() -> None:
    s = _search("nsga2")
    with pytest.raises(InputError, match="at least 2"):
        s.start(3, 0, fit_labels=["dev"])


# --------------------------------------------------------------- bad input
def _assert_refused_in_one_line(text: str, message: str, tmp_path: Path) -> None:
    """``paretogait study run`` of the study ``text``: exit 2, one ``error:`` line with
    ``message``, no study file."""
    study = tmp_path / "bad.toml"
    study.write_text(text, encoding="utf-8")
    out = tmp_path / "bad.h5"
    proc = subprocess.run([sys.executable, "-m", "paretogait", "study", "run", str(study),
                           "--out", str(out)], capture_output=True, text=True, timeout=120,
                          check=False)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    assert message in lines[0]
    assert not out.exists()


@pytest.mark.parametrize(
    ("search", "message"),
    [
        ('name = "pattern_search"\ninitial_weights = [0.5, 0.5, 0.5]', "must sum to 1"),
        ('name = "pattern_search"\ninitial_weights = [1.2, -0.1, -0.1]', "must be >= 0"),
        ('name = "pattern_search"\nmax_evaluations = 0', "search.max_evaluations: must be >= 1; got 0"),
        ('name = "cmaes"\nmax_evaluations = -3', "search.max_evaluations: must be >= 1; got -3"),
        ('name = "cmaes"\npopsize = 1', "search.popsize: must be >= 2; got 1"),
        ('name = "nsga2"\npop_size = 2', "search.pop_size: must be >= 4; got 2"),
        ('name = "pattern_search"\ncontraction = 1.5', "search.contraction: must be < 1 (the limit); got 1.5"),
        ('name = "nsga2"', "needs at least 2"),
    ],
)
def test_bad_search_settings_are_one_line_errors_exit_2(search: str, message: str,
                                                        tmp_path: Path) -> None:
    text = re.sub(r'\[search\]\nname = "lattice"\ndivisions = 6', "[search]\n" + search,
                  QUICKSTART).replace('"{data}', f'"{ROOT}/data')
    _assert_refused_in_one_line(text, message, tmp_path)


# -------------------------------------------------- whole studies, toy twin
def _toy_study(tmp_path: Path, search: str, executor: str = "serial") -> Path:
    text = re.sub(r'\[search\]\nname = "lattice"\ndivisions = 6', "[search]\n" + search,
                  QUICKSTART)
    text = text.replace('kind = "process"\nworkers = 2', f'kind = "{executor}"')
    p = tmp_path / "study.toml"
    p.write_text(text, encoding="utf-8")
    return p


@pytest.mark.parametrize(
    "search",
    [
        'name = "pattern_search"\ninitial_weights = [0.6, 0.2, 0.2]\nmax_evaluations = 150',
        'name = "cmaes"\npopsize = 6\nmax_evaluations = 150\nsigma0 = 0.7',
    ],
)
def test_search_recovers_the_toy_twin_weights(search: str, tmp_path: Path) -> None:
    study = _toy_study(tmp_path, search)
    summary = Study.from_file(study, out=tmp_path / "s.h5").run(progress=False)
    st = open_study(tmp_path / "s.h5")
    best = st.best()
    assert best is not None
    assert summary.best_eval_id == best.eval_id
    assert best.dev < 0.01
    # The toy twin is not identifiable in every direction: while the anchor (0, 0)
    # weighs little the predicted point stays on the segment x0 + x1 = 1, so
    # several weights predict the reference.  What must be recovered is the gait:
    A = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    np.testing.assert_allclose(twin_point(best.w, A), twin_point(W_TWIN, A), atol=2e-3)
    assert summary.n_failed == 0


def test_nsga2_study_stores_a_front_in_deviation_space(tmp_path: Path) -> None:
    text = QUICKSTART.replace(
        '[[reference.metrics]]\nname = "rms_sd"\nlabel = "dev_curve"\nquantities = ["toy_x0", '
        '"toy_x1"]',
        '[[reference.metrics]]\nname = "rms_sd"\nlabel = "dev_x0"\nquantities = ["toy_x0"]\n\n'
        '[[reference.metrics]]\nname = "rms_sd"\nlabel = "dev_x1"\nquantities = ["toy_x1"]')
    text = re.sub(r'\[search\]\nname = "lattice"\ndivisions = 6',
                  '[search]\nname = "nsga2"\npop_size = 8\nmax_evaluations = 48', text)
    text = text.replace('kind = "process"\nworkers = 2', 'kind = "serial"')
    p = tmp_path / "study.toml"
    p.write_text(text, encoding="utf-8")
    Study.from_file(p, out=tmp_path / "s.h5").run(progress=False)
    st = open_study(tmp_path / "s.h5")
    assert len(st.rows("search")) <= 48
    front = st.pareto_deviation
    assert len(front) >= 1
    rows = np.flatnonzero(np.isin(st.columns["eval_id"], front))
    dev = st.columns["deviations"][rows]
    # nothing stored dominates a front member
    alldev = st.columns["deviations"][st.rows("search")]
    for d in dev:
        assert not np.any(np.all(alldev <= d, axis=1) & np.any(alldev < d, axis=1))
    proc = subprocess.run([sys.executable, "-m", "paretogait", "study", "show",
                           str(tmp_path / "s.h5")], capture_output=True, text=True, timeout=120,
                          check=False)
    assert proc.returncode == 0, proc.stderr
    assert f"Pareto front in deviation space: {len(front)} non-dominated" in proc.stdout


def test_deviation_report_is_stored_and_shown(tmp_path: Path) -> None:
    study = _toy_study(tmp_path, 'name = "fixed"\nweights = [[0.5, 0.25, 0.25], '
                                 '[0.1666666666666667, 0.3333333333333333, 0.5]]')
    out = tmp_path / "s.h5"
    Study.from_file(study, out=out).run(progress=False)
    with StudyStore.open(out, "r") as store:
        st = store.read()
        best = st.best()
        report = store.read_report(best.eval_id)
        worse = [int(e) for e in st.columns["eval_id"][st.rows("search")] if e != best.eval_id]
        report_worse = store.read_report(worse[0])
    np.testing.assert_allclose(best.w, W_TWIN, atol=1e-9)
    assert set(report) == {"dev_curve"} and set(report["dev_curve"]) == {"toy_x0", "toy_x1"}
    figs = report["dev_curve"]["toy_x0"]
    assert set(figs) == {"term", "r2", "rmse", "rmse_sd"}
    assert figs["term"] < 1e-3 and figs["r2"] > 0.999
    # the stored deviation is the mean of the stored per-quantity terms
    terms = [report_worse["dev_curve"][q]["term"] for q in ("toy_x0", "toy_x1")]
    row = int(np.flatnonzero(st.columns["eval_id"] == worse[0])[0])
    assert st.columns["deviations"][row][0] == pytest.approx(np.mean(terms), rel=1e-12)
    # constant SD 0.1: the RMSE in SD units is the RMSE / 0.1
    for q in ("toy_x0", "toy_x1"):
        f = report_worse["dev_curve"][q]
        assert f["rmse_sd"] == pytest.approx(f["rmse"] / 0.1, rel=1e-9)
    proc = subprocess.run([sys.executable, "-m", "paretogait", "study", "show", str(out)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert f"best: evaluation {best.eval_id}" in proc.stdout
    assert "per quantity" in proc.stdout and "toy_x1" in proc.stdout and "R^2" in proc.stdout


@pytest.mark.parametrize(
    "search",
    [
        'name = "pattern_search"\nmax_evaluations = 20',
        'name = "cmaes"\npopsize = 4\nmax_evaluations = 12',
        'name = "nsga2"\npop_size = 4\nmax_evaluations = 12',
    ],
)
def test_every_search_warm_starts_from_the_nearest_completed_weights(
    search: str, tmp_path: Path, monkeypatch
) -> None:
    from paretogait import runner

    text = _toy_study(tmp_path, search).read_text()
    if "nsga2" in search:
        text = text.replace(
            '[[reference.metrics]]\nname = "rms_sd"\nlabel = "dev_curve"\nquantities = ["toy_x0", '
            '"toy_x1"]',
            '[[reference.metrics]]\nname = "rms_sd"\nlabel = "a"\nquantities = ["toy_x0"]\n\n'
            '[[reference.metrics]]\nname = "rms_sd"\nlabel = "b"\nquantities = ["toy_x1"]')
    (tmp_path / "study.toml").write_text(text)
    seen = []
    real = runner.run_task

    def spy(task):
        seen.append((task.role, task.w.copy(), task.warm_start))
        return real(task)

    monkeypatch.setattr(runner, "run_task", spy)
    study = Study.from_file(tmp_path / "study.toml", out=tmp_path / "s.h5")
    candidates = []
    real_nearest = study._nearest

    def nearest_spy(done, w):
        completed = [(ev.eval_id, ev.w.copy()) for ev in done.values()
                     if ev.role == "search" and ev.state == "COMPLETE"]
        candidates.append(completed)
        return real_nearest(done, w)

    monkeypatch.setattr(study, "_nearest", nearest_spy)
    study.run(progress=False)
    search_tasks = [t for t in seen if t[0] == "search"]
    assert len(search_tasks) >= 8 and len(candidates) == len(search_tasks)
    with StudyStore.open(tmp_path / "s.h5", "r") as store:
        n_warm = 0
        for (_, w, warm), completed in zip(search_tasks, candidates):
            if not completed:
                assert warm is None
                continue
            n_warm += 1
            nearest = min(completed, key=lambda c: float(np.linalg.norm(c[1] - w)))[0]
            np.testing.assert_array_equal(warm.solution["x"], store.read_solution(nearest)["x"])
    assert n_warm >= len(search_tasks) // 3


@pytest.mark.parametrize(
    "search",
    ['name = "pattern_search"\nmax_evaluations = 20',
     'name = "cmaes"\npopsize = 4\nmax_evaluations = 13\nask_start = true'],
)
def test_warm_start_start_starts_every_solve_from_the_first_evaluation(
    search: str, tmp_path: Path, monkeypatch
) -> None:

    text = _toy_study(tmp_path, search, executor="process").read_text()
    text = text.replace("[study]\n", "[study]\nwarm_start = \"start\"\n", 1)
    (tmp_path / "study.toml").write_text(text)
    study = Study.from_file(tmp_path / "study.toml", out=tmp_path / "s.h5")
    seen = []
    real_first = study._first

    def first_spy(done):
        res = real_first(done)
        seen.append(None if res is None else np.asarray(res.solution["x"]).copy())
        return res

    monkeypatch.setattr(study, "_first", first_spy)
    monkeypatch.setattr(study, "_nearest", lambda done, w: pytest.fail("nearest asked"))
    study.run(progress=False)
    st = open_study(tmp_path / "s.h5")
    rows = st.rows("search")
    first = int(min(st.columns["eval_id"][rows]))
    with StudyStore.open(tmp_path / "s.h5", "r") as store:
        x_first = store.read_solution(first)["x"]
    # the first solve is cold (submitted alone, before anything was stored);
    # every later one starts from the first evaluation's solution
    assert seen[0] is None and len(seen) == len(rows) >= 12
    for x in seen[1:]:
        np.testing.assert_array_equal(x, x_first)
    np.testing.assert_allclose(st.columns["w"][rows][np.argmin(st.columns["eval_id"][rows])],
                               1 / 3)


def test_pattern_search_min_decrease_ignores_noise_sized_gains() -> None:
    # a deviation flat up to 1e-5 (solver noise): simple decrease follows the noise and
    # grows the mesh; with min_decrease = 1e-4 no poll succeeds and the mesh shrinks
    def f(w):
        return [1e-5 * (1.0 - w[0])]

    simple = _search("pattern_search", initial_weights=[0.25] * 4, function_tol=0.0,
                     max_evaluations=60)
    _drive(simple, f, n_obj=4)
    assert simple.x_[0] == pytest.approx(1.0)  # followed the 1e-5 slope to the vertex
    strict = _search("pattern_search", initial_weights=[0.25] * 4, function_tol=0.0,
                     min_decrease=1e-4, max_evaluations=60)
    _drive(strict, f, n_obj=4)
    np.testing.assert_allclose(strict.x_, 0.25)
    assert strict.stop_reason_ == "mesh_size"


def _warm_starts_of_a_run(study: Path, out: Path, monkeypatch) -> list:
    """Run ``study`` into ``out`` and return the ``warm_start`` of every solve task, in order."""
    from paretogait import runner

    seen = []
    real = runner.run_task

    def spy(task):
        seen.append(task.warm_start)
        return real(task)

    monkeypatch.setattr(runner, "run_task", spy)
    Study.from_file(study, out=out).run(progress=False)
    return seen


def test_warm_start_from_reads_the_start_solution_of_another_study(tmp_path: Path,
                                                                  monkeypatch) -> None:
    # a source study of the same problem: its first search evaluation is the start
    src = _toy_study(tmp_path, 'name = "fixed"\nweights = [[0.5, 0.25, 0.25]]')
    src.write_text(src.read_text().replace("[study]\n", '[study]\nwarm_start = "start"\n', 1))
    Study.from_file(src, out=tmp_path / "src.h5").run(progress=False)
    st = open_study(tmp_path / "src.h5")
    first = int(min(st.columns["eval_id"][st.rows("search")]))
    with StudyStore.open(tmp_path / "src.h5", "r") as store:
        x_src = store.read_solution(first)["x"]
    text = src.read_text().replace(
        'warm_start = "start"\n', f'warm_start = "start"\nwarm_start_from = "{tmp_path}/src.h5"\n')
    text = text.replace("weights = [[0.5, 0.25, 0.25]]", "weights = [[0.2, 0.3, 0.5], [0.6, 0.3, 0.1]]")
    (tmp_path / "twin.toml").write_text(text)
    seen = _warm_starts_of_a_run(tmp_path / "twin.toml", tmp_path / "twin.h5", monkeypatch)
    assert len(seen) == 2  # no anchor solve in the toy's fixed study: both search solves
    for warm in seen:
        np.testing.assert_array_equal(warm.solution["x"], x_src)


@pytest.mark.parametrize(
    ("study_lines", "message"),
    [
        ('warm_start_from = "nowhere.h5"', "'warm_start_from' is only allowed with warm_start = 'start'"),
        ('warm_start = "start"\nwarm_start_from = "nowhere.h5"', "study file not found"),
        ('warm_start = "sometimes"', "warm_start"),
    ],
)
def test_bad_warm_start_settings_are_one_line_errors_exit_2(study_lines: str, message: str,
                                                            tmp_path: Path) -> None:
    text = QUICKSTART.replace('"{data}', f'"{ROOT}/data').replace(
        "[study]\n", f"[study]\n{study_lines}\n", 1)
    _assert_refused_in_one_line(text, message, tmp_path)


def test_warm_start_from_a_study_of_another_problem_is_a_one_line_error(tmp_path: Path) -> None:
    src = _toy_study(tmp_path, 'name = "fixed"\nweights = [[0.5, 0.25, 0.25]]')
    src.write_text(src.read_text().replace("[study]\n", '[study]\nwarm_start = "start"\n', 1))
    Study.from_file(src, out=tmp_path / "src.h5").run(progress=False)
    # the same study with another solver setting: another lower-level problem
    text = src.read_text().replace(
        'warm_start = "start"\n', f'warm_start = "start"\nwarm_start_from = "{tmp_path}/src.h5"\n')
    text = text.replace('name = "toy_analytic"\n', 'name = "toy_analytic"\ntol = 1e-9\n')
    (tmp_path / "other.toml").write_text(text)
    out = tmp_path / "other.h5"
    proc = subprocess.run([sys.executable, "-m", "paretogait", "study", "run",
                           str(tmp_path / "other.toml"), "--out", str(out)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "is a study of another lower-level problem" in lines[0], lines
    assert not out.exists()


def test_warm_start_from_a_solution_file(tmp_path: Path, monkeypatch) -> None:
    """``warm_start_from`` also takes a solution file (``study export --solution``): every solve starts there."""
    from paretogait.solution_file import from_study, write_solution_file

    src = _toy_study(tmp_path, 'name = "fixed"\nweights = [[0.5, 0.25, 0.25], [0.2, 0.6, 0.2]]')
    src.write_text(src.read_text().replace("[study]\n", '[study]\nwarm_start = "start"\n', 1))
    Study.from_file(src, out=tmp_path / "src.h5").run(progress=False)
    st = open_study(tmp_path / "src.h5")
    second = int(max(st.columns["eval_id"][st.rows("search")]))  # not the start a study file would give
    stored = from_study(tmp_path / "src.h5", second)
    write_solution_file(tmp_path / "s.npz", stored)
    text = src.read_text().replace(
        'warm_start = "start"\n', f'warm_start = "start"\nwarm_start_from = "{tmp_path}/s.npz"\n')
    (tmp_path / "twin.toml").write_text(text)
    seen = _warm_starts_of_a_run(tmp_path / "twin.toml", tmp_path / "twin.h5", monkeypatch)
    assert len(seen) == 2
    for warm in seen:
        np.testing.assert_array_equal(warm.solution["x"], stored.solution["x"])
    # a solution of another lower-level problem, or no solution file at all: one line, exit 2
    other = text.replace('name = "toy_analytic"\n', 'name = "toy_analytic"\ntol = 1e-9\n')
    _assert_refused_in_one_line(other, "of another lower-level problem", tmp_path)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    _assert_refused_in_one_line(text.replace("s.npz", "junk.npz"), "not a readable paretogait solution file",
                                tmp_path)
