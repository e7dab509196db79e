"""The reflex lower level: design vector, fitness, CMA-ES (seeded, parallel, resumable) and the solver plugin."""

from __future__ import annotations

import itertools
import json
from dataclasses import replace

import numpy as np
import pytest
from paretogait_plugins.models.gait2d import Gait2D
from paretogait_plugins.objectives.metabolic_rate import MetabolicRate
from paretogait_plugins.objectives.torque_effort import TorqueEffort
from paretogait_plugins.scalarizations.weighted_sum import WeightedSum
from paretogait_plugins.solvers.reflex import (
    ReflexSolver,
    default_initial_state,
    load_design,
    save_design,
)
from paretogait_plugins.solvers.reflex.design import ReflexDesign
from paretogait_plugins.solvers.reflex.fitness import Evaluator, FitnessSettings
from paretogait_plugins.solvers.reflex.optimize import optimize, walking_criterion
from paretogait_plugins.solvers.reflex.parameters import ParameterBoundsError

from paretogait.errors import InputError
from paretogait.interfaces import Normalization, Problem


@pytest.fixture(scope="module")
def problem():
    model = Gait2D(body_mass=62.0, height=1.70)
    return Problem(model=model, objectives=[MetabolicRate(), TorqueEffort()], scalarization=WeightedSum(),
                   normalization=Normalization(np.zeros(2), np.array([2e5, 50.0])), token="reflex-test")


W = np.array([0.5, 0.5])


def test_design_vector_names_bounds_and_initial_state(problem):
    d = ReflexDesign(problem.model, timestep=0.002)
    assert len(d) == d.n_controller + 14 and len(set(d.names)) == len(d)
    x = d.space.default
    np.testing.assert_allclose(d.to_x(d.to_z(x)), x, atol=1e-12)
    st = d.initial_state(x, 1.3)
    ref = default_initial_state(problem.model, speed=1.3)
    np.testing.assert_allclose(st["q"], ref["q"], atol=1e-12)  # zero offsets: the default posture
    np.testing.assert_allclose(st["qdot"], ref["qdot"], atol=1e-12)
    x2 = d.vector({"init.knee_angle_r": -0.3, "init.speed_factor": 0.2})
    st2 = d.initial_state(x2, 1.3)
    c = problem.model.coordinate_names()
    assert st2["q"][c.index("knee_angle_r")] == pytest.approx(ref["q"][c.index("knee_angle_r")] - 0.3)
    assert st2["qdot"][c.index("pelvis_tx")] == pytest.approx(1.3 * 1.2)
    x3 = d.vector({"init.knee_angle_l": -0.3, "init.ankle_angle_l": 0.2})
    for xx in (x, x2, x3):  # the lowest contact sphere starts 2 mm above the ground
        q = d.initial_state(xx, 1.3)["q"]
        clearance = np.asarray(problem.model.casadi_view().functions["kinematics"](q=q)["clearance"])
        assert clearance.min() == pytest.approx(0.002, abs=1e-9)
    with pytest.raises(ParameterBoundsError, match="init.speed_factor"):
        d.vector({"init.speed_factor": 2.0})
    with pytest.raises(ParameterBoundsError, match="unknown reflex design parameter"):
        d.vector({"init.nope": 0.0})


def test_fitness_penalises_a_fall_by_the_time_lost(problem):
    s = FitnessSettings(speed=1.3, duration=1.0, min_pelvis_height=0.6)
    d = ReflexDesign(problem.model, timestep=s.timestep)
    ev = Evaluator(problem, s, d)
    ok = ev.score(d.space.default, W)
    assert ok.status == "completed" and ok.time_reached == pytest.approx(1.0)
    assert ok.fitness < s.fall_penalty * 0.01 + s.speed_penalty + s.effort_cap
    fall = Evaluator(problem, replace(s, min_pelvis_height=1.5), d).score(d.space.default, W)  # always "fallen"
    assert fall.status == "fall_pelvis_height" and fall.time_reached < 0.01
    assert fall.fitness >= s.fall_penalty * (1 - fall.time_reached) - 1e-9
    assert fall.effort == s.effort_cap and fall.fitness > ok.fitness


def _run(problem, tmp_path=None, **kw):
    s = FitnessSettings(speed=1.3, duration=0.3)
    args = {"popsize": 4, "max_generations": 2, "seed": 7, "workers": 1}
    args.update(kw)
    return optimize(problem, W, s, **args)


def test_cmaes_is_seeded_and_reproducible(problem):
    a, b = _run(problem), _run(problem)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.score.fitness == b.score.fitness and a.evaluations == 8 + 1 and a.generations == 2  # + the start design
    c = _run(problem, seed=8)
    assert not np.array_equal(a.x, c.x)


def test_population_evaluated_in_two_processes_gives_the_serial_result(problem):
    serial, parallel = _run(problem), _run(problem, workers=2)
    np.testing.assert_array_equal(serial.x, parallel.x)
    assert serial.score.fitness == parallel.score.fitness


def test_cmaes_resumes_from_its_checkpoint_at_generation_granularity(problem, tmp_path):
    ck = tmp_path / "run.pkl"
    full = _run(problem, max_generations=3)
    first = _run(problem, max_generations=2, checkpoint=ck)
    assert ck.exists() and first.generations == 2
    resumed = _run(problem, max_generations=3, checkpoint=ck)
    assert resumed.generations == 3 and resumed.evaluations == 12 + 1
    np.testing.assert_array_equal(resumed.x, full.x)
    assert [h["best_fitness"] for h in resumed.history] == [h["best_fitness"] for h in full.history]
    with pytest.raises(InputError, match="belongs to a different optimisation"):
        _run(problem, max_generations=3, checkpoint=ck, seed=99)
    ck.write_bytes(b"not a pickle")
    with pytest.raises(InputError, match="cannot be read"):
        _run(problem, checkpoint=ck)


def test_walking_criterion():
    from paretogait_plugins.solvers.reflex.fitness import CandidateScore

    good = CandidateScore(1.0, "completed", 10.0, 1.25, 1.36, 0.5)
    assert walking_criterion(good, 1.3)
    assert not walking_criterion(replace(good, speed_second=1.45), 1.3)
    assert not walking_criterion(replace(good, status="fall_trunk_angle"), 1.3)
    # a shuffle: the right speed for the whole run, but the feet never unload
    assert not walking_criterion(replace(good, heel_strikes=2), 1.3, min_heel_strikes=8)
    assert walking_criterion(replace(good, heel_strikes=8), 1.3, min_heel_strikes=8)


def test_solver_returns_the_collocation_record(problem):
    solver = ReflexSolver(duration=1.2, generations=1, popsize=2, workers=1)
    r = solver.solve(problem, W)
    assert r.state == "COMPLETE", r.message
    assert r.F.shape == (2,) and np.all(np.isfinite(r.F)) and r.F_norm is not None
    tr = r.trajectory
    for name in ("q", "qdot", "qddot", "a", "e", "F_muscle", "grf_r", "grf_l", "tau", "edot"):
        assert name in tr.signals and tr.signals[name].shape[1] == tr.time.size
    assert tr.distance > 0 and r.iterations == 1 and r.solution["x"].size == len(solver.design_names(problem.model))
    assert r.info["time_reached"] == pytest.approx(1.2)
    # F is the objectives evaluated on the returned trajectory
    assert r.F[0] == pytest.approx(problem.objectives[0].evaluate(tr))


def test_solver_fail_record_keeps_the_design(problem):
    solver = ReflexSolver(duration=0.5, generations=1, popsize=2, workers=1, min_pelvis_height=1.5)
    r = solver.solve(problem, W)
    assert r.state == "FAIL" and r.status == "fell:fall_pelvis_height" and "x" in r.solution


def test_warm_start_starts_from_the_given_design(problem):
    solver = ReflexSolver(duration=0.4, generations=0, workers=1)
    d = ReflexDesign(problem.model, timestep=0.002)
    x = d.vector({"SOL.stance.G": 1.5, "init.speed_factor": 0.1})
    from paretogait.records import SolveResult

    warm = SolveResult(state="COMPLETE", F=np.zeros(2), solution={"x": x})
    r = solver.solve(problem, W, warm_start=warm)
    np.testing.assert_allclose(r.solution["x"], x)


def test_design_files_round_trip_and_bad_files(problem, tmp_path):
    names = ReflexSolver().design_names(problem.model)
    x = ReflexDesign(problem.model, timestep=0.002).vector({"GAS.stance.G": 2.0})
    p = tmp_path / "d.json"
    save_design(p, names, x, speed=1.3)
    np.testing.assert_allclose(load_design(p, names), x)
    solver = ReflexSolver(initial=str(p))
    np.testing.assert_allclose(solver.initial_design(problem.model), x)
    with pytest.raises(InputError, match="does not exist"):
        load_design(tmp_path / "missing.json", names)
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(InputError, match="not valid JSON"):
        load_design(tmp_path / "bad.json", names)
    (tmp_path / "other.json").write_text(json.dumps({"values": {}}))
    with pytest.raises(InputError, match="not a reflex design file"):
        load_design(tmp_path / "other.json", names)
    doc = json.loads(p.read_text())
    doc["values"]["XYZ.gain"] = 1.0
    (tmp_path / "unknown.json").write_text(json.dumps(doc))
    with pytest.raises(InputError, match="unknown parameter"):
        load_design(tmp_path / "unknown.json", names)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"speed": 0.0}, r"solver\.speed: must be > 0"),
        ({"speed": -1.0}, r"solver\.speed: must be > 0"),
        ({"timestep": 0.01}, r"solver\.timestep: must be <= 0\.005"),
        ({"generations": -1}, r"solver\.generations: must be >= 0"),
        ({"generations": 10**7}, r"solver\.generations: must be <= 100000 \(the limit\)"),
        ({"popsize": 1}, r"solver\.popsize: must be 0 \(CMA-ES's default\) or >= 2"),
        ({"sigma0": 0.9}, r"solver\.sigma0: must be <= 0\.5"),
        ({"workers": -1}, r"solver\.workers: must be >= 0"),
        ({"workers": 10**6}, r"solver\.workers: must be <= 1024 \(the limit\)"),
        ({"duration": 1e6}, r"solver\.duration: must be <= 600 \(the limit\)"),
        ({"effort_weight": -1.0}, r"solver\.effort_weight: must be >= 0"),
        ({"fall_penalty": float("nan")}, r"solver\.fall_penalty: must be a finite number"),
        ({"record_every": 0}, r"solver\.record_every: must be >= 1"),
        ({"speed_tolerance": 1.0}, r"solver\.speed_tolerance: must be < 1"),
        ({"executor": "mpi"}, r"solver\.executor: "),
        ({"executor": "dask"}, r"solver\.address: must be the Dask scheduler address"),
    ],
)
def test_bad_settings_are_named(kw, match):
    """Every constraint is declared once, in the constructor's signature (or check_settings)."""
    from paretogait import registry
    from paretogait.errors import ConfigError

    with pytest.raises(ConfigError, match=match):
        registry.create("solvers", "reflex", kw, where="solver")


def test_fast_signals_equal_the_casadi_signals(problem):
    """The CMA-ES loop's compiled path to edot, lMtilde, vM, com... equals the CasADi view's signals."""
    from paretogait_plugins.solvers.reflex.record import FastSignals, _signals, signals_function

    s = FitnessSettings(speed=1.3, duration=0.6)
    d = ReflexDesign(problem.model, timestep=s.timestep)
    res = Evaluator(problem, s, d).simulate(d.space.default)
    keep = np.arange(0, len(res.time), 3)
    names = tuple(sorted(problem.model.signals()))  # every signal: recorded ones copied, the rest compiled
    fast = _signals(problem.model, res, keep, FastSignals(problem.model, names))
    slow = _signals(problem.model, res, keep, signals_function(problem.model, names))
    assert set(fast) == set(slow) == set(names)
    for k in names:
        np.testing.assert_allclose(fast[k], slow[k], rtol=1e-9, atol=1e-9, err_msg=k)
    assert np.ptp(fast["edot"]) > 1.0  # a moving, metabolising model


def test_objective_evaluate_caches_its_functions_and_stays_correct():
    from paretogait.records import Trajectory

    obj = MetabolicRate()
    t1 = Trajectory(time=[0.0, 1.0], distance=1.0, signals={"edot": [[30.0, 30.0], [40.0, 40.0]]})
    t2 = Trajectory(time=[0.0, 0.5, 1.0], distance=2.0, signals={"edot": [[10.0, 10.0, 10.0], [0.0, 0.0, 0.0]]})
    assert obj.evaluate(t1) == pytest.approx(2500.0)
    assert obj.evaluate(t2) == pytest.approx(50.0)  # a new node count after a cached one
    assert obj.evaluate(t1) == pytest.approx(2500.0)
    import pickle

    assert "evaluate_cache_" not in pickle.loads(pickle.dumps(obj)).__dict__


def test_knee_limit_penalty_adds_the_mean_squared_hyperextension(problem):
    s0 = FitnessSettings(speed=1.3, duration=1.0)
    d = ReflexDesign(problem.model, timestep=s0.timestep)
    base = Evaluator(problem, s0, d).score(d.space.default, W)
    ev = Evaluator(problem, replace(s0, limit_penalty=2.0, knee_limit=-0.2), d)
    res = ev.simulate(d.space.default)
    c = res.coordinate_names
    expected = sum(np.mean((np.maximum(res.q[:, c.index(k)] + 0.2, 0) / 0.1) ** 2)
                   for k in ("knee_angle_r", "knee_angle_l"))
    assert expected > 0
    assert ev.score(d.space.default, W).fitness == pytest.approx(base.fitness + 2.0 * expected, rel=1e-12)


def test_grf_penalty_adds_the_mean_excess_of_each_foot_over_the_limit(problem):
    """SCONE's GRF measure: the time mean of each foot's vertical GRF above ``grf_limit`` body weights."""
    s0 = FitnessSettings(speed=1.3, duration=1.0)
    d = ReflexDesign(problem.model, timestep=s0.timestep)
    base = Evaluator(problem, s0, d).score(d.space.default, W)
    ev = Evaluator(problem, replace(s0, grf_penalty=3.0, grf_limit=0.6), d)
    res = ev.simulate(d.space.default)
    bw = problem.model.weight
    expected = np.mean(np.maximum(res.grf_r[:, 1] / bw - 0.6, 0) + np.maximum(res.grf_l[:, 1] / bw - 0.6, 0))
    assert expected > 0.01  # the start posture loads the feet above 0.6 BW
    sc = ev.score(d.space.default, W)
    assert sc.fitness == pytest.approx(base.fitness + 3.0 * expected, rel=1e-12)
    assert sc.peak_grf_bw == pytest.approx(max(res.grf_r[:, 1].max(), res.grf_l[:, 1].max()) / bw)
    # a limit above the peak costs nothing
    high = Evaluator(problem, replace(s0, grf_penalty=3.0, grf_limit=sc.peak_grf_bw + 0.1), d)
    assert high.score(d.space.default, W).fitness == pytest.approx(base.fitness, rel=1e-12)


def _default_run(problem, duration=0.6):
    """A short run of the default design: settings, design, its score and its simulation."""
    s0 = FitnessSettings(speed=1.3, duration=duration)
    d = ReflexDesign(problem.model, timestep=s0.timestep)
    base = Evaluator(problem, s0, d).score(d.space.default, W)
    return s0, d, base, Evaluator(problem, s0, d).simulate(d.space.default)


def _stride_spans(res, fy, threshold):
    """Heel strike to the next heel strike of one foot (sample indices); the whole run with fewer than two."""
    from paretogait_plugins.solvers.reflex.record import heel_strikes

    hs = np.searchsorted(res.time, heel_strikes(res.time, fy, threshold))
    return list(itertools.pairwise(hs)) if hs.size >= 2 else [(0, len(res.time))]


def test_step_penalty_charges_each_missing_heel_strike(problem):
    from paretogait_plugins.solvers.reflex.record import heel_strikes

    s0, d, base, res = _default_run(problem, 1.0)
    n = int(heel_strikes(res.time, res.grf_r[:, 1], s0.contact_threshold).size)
    assert base.heel_strikes == n
    ev = Evaluator(problem, replace(s0, step_penalty=40.0, min_heel_strikes=n + 4), d)
    assert ev.score(d.space.default, W).fitness == pytest.approx(base.fitness + 40.0 * 4 / (n + 4), rel=1e-12)
    enough = Evaluator(problem, replace(s0, step_penalty=40.0, min_heel_strikes=max(n, 1)), d)
    assert enough.score(d.space.default, W).fitness == pytest.approx(
        base.fitness + (40.0 if n == 0 else 0.0), rel=1e-12)


def test_grf_peak_penalty_charges_each_contact_peak_over_the_limit(problem):
    """Each foot's contact periods (debounced) add their peak's excess over ``grf_peak_limit`` BW, per second."""
    from paretogait_plugins.solvers.reflex.record import contact_mask

    s0, d, base, res = _default_run(problem, 1.0)
    bw = problem.model.weight
    expected = 0.0
    for grf in (res.grf_r, res.grf_l):
        fy = grf[:, 1]
        on = contact_mask(res.time, fy, s0.contact_threshold)
        start = None
        for k in range(len(on) + 1):
            if k < len(on) and on[k] and start is None:
                start = k
            elif (k == len(on) or not on[k]) and start is not None:
                expected += max(fy[start:k].max() / bw - 0.6, 0.0)
                start = None
    assert expected > 0.1  # the start posture loads the feet above 0.6 BW
    ev = Evaluator(problem, replace(s0, grf_peak_penalty=2.0, grf_peak_limit=0.6), d)
    assert ev.score(d.space.default, W).fitness == pytest.approx(base.fitness + 2.0 * expected / 1.0, rel=1e-12)
    high = Evaluator(problem, replace(s0, grf_peak_penalty=2.0, grf_peak_limit=base.peak_grf_bw + 0.1), d)
    assert high.score(d.space.default, W).fitness == pytest.approx(base.fitness, rel=1e-12)


def test_knee_stride_terms_charge_each_strides_flexion_shortfall_and_extension_excess(problem):
    """knee_flexion_penalty: each stride's largest flexion below min_knee_flexion; knee_peak_penalty: its
    largest extension over knee_limit (squared per 0.1 rad, averaged).  With fewer than two heel strikes
    of a foot, its knee's whole run is the one stride."""
    s0, d, base, res = _default_run(problem)
    short, over = [], []
    for side, grf in zip(problem.model.layout().sides, (res.grf_r, res.grf_l)):
        flexion = -res.q[:, res.coordinate_names.index(side.coordinates["knee"])]
        spans = _stride_spans(res, grf[:, 1], s0.contact_threshold)
        short += [max(1.2 - flexion[a:b].max(), 0.0) / 0.1 for a, b in spans]
        over += [max(0.5 - flexion[a:b].min(), 0.0) / 0.1 for a, b in spans]
    flex, ext = float(np.mean(np.square(short))), float(np.mean(np.square(over)))
    assert flex > 1.0  # the default design does not flex a knee by 1.2 rad in 0.6 s
    assert ext > 1.0  # every stride's knee is straighter than 0.5 rad of flexion at some point
    for settings, extra in (
        ({"knee_flexion_penalty": 0.5, "min_knee_flexion": 1.2}, 0.5 * flex),
        ({"knee_flexion_penalty": 0.5, "min_knee_flexion": 0.0}, 0.0),
        ({"knee_peak_penalty": 0.25, "knee_limit": -0.5}, 0.25 * ext),
        ({"knee_peak_penalty": 0.25, "knee_limit": 1.0}, 0.0),
    ):
        ev = Evaluator(problem, replace(s0, **settings), d)
        assert ev.score(d.space.default, W).fitness == pytest.approx(base.fitness + extra, rel=1e-12), settings


def test_stride_penalty_charges_strides_outside_the_stance_and_duration_bounds(problem):
    """A stride's stance fraction (debounced contact) and duration outside their bounds, squared per 0.1."""
    from paretogait_plugins.solvers.reflex.record import contact_mask

    s0, d, base, res = _default_run(problem)
    bounds = {"stance_min": 0.95, "stance_max": 0.97, "cycle_min": 2.0, "cycle_max": 3.0}
    bad = []
    for grf in (res.grf_r, res.grf_l):
        on = contact_mask(res.time, grf[:, 1], s0.contact_threshold)
        spans = _stride_spans(res, grf[:, 1], s0.contact_threshold)
        for a, b in spans:
            st, dur = on[a:b].mean(), res.time[b - 1] - res.time[a]
            out_st = max(0.95 - st, 0.0) + max(st - 0.97, 0.0)
            out_d = max(2.0 - dur, 0.0)  # 0.6 s of simulation: every stride is shorter than 2 s
            assert out_d > 1.0
            bad.append((out_st / 0.1) ** 2 + (out_d / 0.1) ** 2)
    ev = Evaluator(problem, replace(s0, stride_penalty=0.1, **bounds), d)
    assert ev.score(d.space.default, W).fitness == pytest.approx(base.fitness + 0.1 * np.mean(bad), rel=1e-12)
    wide = Evaluator(problem, replace(s0, stride_penalty=0.1, stance_min=0.0, stance_max=1.0, cycle_min=0.0), d)
    assert wide.score(d.space.default, W).fitness == pytest.approx(base.fitness, rel=1e-12)


def test_flight_penalty_charges_the_fraction_of_raw_samples_with_both_feet_off(problem):
    """Both feet's raw vertical GRF at or below the contact threshold (no debouncing), as a fraction of the run."""
    s0, d, base, res = _default_run(problem)
    thr = 0.45 * problem.model.weight  # a threshold at which part of the 0.6 s counts as "both off"
    off = (res.grf_r[:, 1] <= thr) & (res.grf_l[:, 1] <= thr)
    assert 0.02 < off.mean() < 0.98
    plain = Evaluator(problem, replace(s0, contact_threshold=thr), d).score(d.space.default, W)
    ev = Evaluator(problem, replace(s0, contact_threshold=thr, flight_penalty=7.0), d)
    assert ev.score(d.space.default, W).fitness == pytest.approx(plain.fitness + 7.0 * off.mean(), rel=1e-12)
    # at the default threshold only the drop from the start posture is off the ground: a smaller, nonzero cost
    off0 = (res.grf_r[:, 1] <= s0.contact_threshold) & (res.grf_l[:, 1] <= s0.contact_threshold)
    assert 0.0 < off0.mean() < off.mean()
    ev0 = Evaluator(problem, replace(s0, flight_penalty=7.0), d)
    assert ev0.score(d.space.default, W).fitness == pytest.approx(base.fitness + 7.0 * off0.mean(), rel=1e-12)


def test_the_start_design_is_scored_so_the_result_is_never_worse(problem):
    s = FitnessSettings(speed=1.3, duration=0.4)
    d = ReflexDesign(problem.model, timestep=s.timestep)
    x0 = d.vector({"init.speed_factor": 0.05})
    start = Evaluator(problem, s, d).score(x0, W)
    res = optimize(problem, W, s, x0=x0, popsize=4, max_generations=1, seed=5, workers=1)
    assert res.score.fitness <= start.fitness + 1e-12


def test_population_through_the_thread_and_dask_executors_gives_the_serial_result(problem):
    serial = _run(problem)
    threads = _run(problem, workers=2, executor="thread")
    np.testing.assert_array_equal(serial.x, threads.x)
    distributed = pytest.importorskip("distributed", reason="install the 'distributed' extra")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1") as cluster:
        on_dask = _run(problem, workers=2, executor="dask", address=cluster.scheduler_address)
    np.testing.assert_array_equal(serial.x, on_dask.x)
    assert serial.score.fitness == on_dask.score.fitness


def test_a_design_reused_at_another_speed_keeps_its_initial_velocity(problem, tmp_path):
    d = ReflexDesign(problem.model, timestep=0.002)
    x = d.vector({"init.speed_factor": 0.2})
    names = d.names
    p = tmp_path / "run.json"
    save_design(p, names, x, speed=2.0)
    solver = ReflexSolver(speed=3.0, initial=str(p))
    x3 = solver.initial_design(problem.model)
    c = problem.model.coordinate_names().index("pelvis_tx")
    v2 = d.initial_state(x, 2.0)["qdot"][c]
    v3 = d.initial_state(x3, 3.0)["qdot"][c]
    assert v2 == pytest.approx(2.4) and v3 == pytest.approx(v2)
    far = d.for_speed(x, 1.0, 3.0)  # 1.2 m/s at a 3 m/s target: the factor clips at its lower bound
    assert far[d.space.index["init.speed_factor"]] == d.space.lower[d.space.index["init.speed_factor"]]


def test_robust_fitness_is_the_mean_over_perturbed_initial_speeds(problem):
    s0 = FitnessSettings(speed=1.3, duration=0.8)
    d = ReflexDesign(problem.model, timestep=s0.timestep)
    x = d.space.default
    ev0 = Evaluator(problem, s0, d)
    runs = [ev0._score_run(ev0.simulate(x, speed_scale=k), W).fitness for k in (1.0, 0.9, 1.1)]
    assert len(set(runs)) == 3  # the perturbed starts differ
    robust = Evaluator(problem, replace(s0, robust_perturbation=0.1), d).score(x, W)
    assert robust.fitness == pytest.approx(np.mean(runs), rel=1e-12)
    assert ev0.score(x, W).fitness == pytest.approx(runs[0], rel=1e-12)
