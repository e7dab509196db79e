"""Forward-simulation speed and CMA-ES time-to-walk of the reflex lower level (run on demand).

    # real-time factor, one core
    taskset -c 1 python tests/benchmarks/bench_reflex.py rtf [--design data/reflex/walking_1.3.json]
    # CMA-ES from the controller defaults to the walking criterion, two cores
    python tests/benchmarks/bench_reflex.py walk [--workers 2] [--seed 0] [--max-generations 800]

``rtf`` simulates the stored walking design for 10 s (the study's model,
controller included: muscle forces, reflex laws, MuJoCo) and prints the
real-time factor (simulated seconds per wall second) of the compiled loop at
1 ms and 2 ms (best and median of ``--repeat`` runs: on the 2-core virtual
machine the same run varies by up to 50 %) and of bare ``mj_step`` on the
same model (no muscles, no controller; 5 s, timed right before and after
each 2 ms run so that both see the same load), and the ratio of the two 2 ms
rates (the figure issue 15 asks to reach 0.8; more robust under load than
either rate): best against best, and the median over the runs of each run
against its neighbouring bare runs, after a warm-up (Numba's compilation and the C compilation of
the model's force step excluded; both are cached on disk).  ``--profile``
adds the cost per call of the parts of a step, each timed in a compiled
loop over the recorded walking states.

``rtf`` also prints the figure with compliant tendons (``tendons = "compliant"``,
the same design and posture, at 2 ms: the model's linearly implicit tendon-force
step is stable there; over the first second, as the rigid-tendon design falls
after about 1 s with compliant tendons).

``walk`` runs CMA-ES (``studies/walking_reflex.toml``'s fitness, population
on ``--workers`` processes) from the controller's default parameters until
the best design walks the 10 s without falling with both half-run speeds
within 10 % of 1.3 m/s, and prints the wall time, generations and
simulations it took.

Targets printed beside the figures: RTF >= 150 and >= 0.8x bare mj_step (one core), < 30 min to walk.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import datetime
import platform
import time
from pathlib import Path

import numpy as np
from machine import cpu_model  # tests/benchmarks/machine.py, beside this script

ROOT = Path(__file__).resolve().parents[2]


def machine() -> str:
    cpu = cpu_model()
    import mujoco
    import numba

    aff = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    return (f"{datetime.datetime.now().astimezone().isoformat(timespec='seconds')}; {cpu}; "
            f"{os.cpu_count()} cores, this process on {aff}; Python {platform.python_version()}, "
            f"MuJoCo {mujoco.__version__}, Numba {numba.__version__}")


def build(study: Path):
    from paretogait.config import load_study_file
    from paretogait.runner import build_study

    return build_study(load_study_file(study))


def rtf(args: argparse.Namespace) -> None:
    import mujoco
    from paretogait_plugins.solvers.reflex.controller import ReflexController
    from paretogait_plugins.solvers.reflex.simulate import ReflexSimulation

    built = build(args.study)
    model, solver = built.problem.model, built.solver
    design = solver.design(model)
    x = solver.initial_design(model) if args.design is None else None
    base = solver.fitness_settings().base_state  # a shaped design's start: the reference's heel strike
    if args.design is not None:
        from paretogait_plugins.solvers.reflex.solver import design_base_state, load_design

        stored = load_design(args.design, design.names)
        x = np.where(np.isnan(stored), design.space.default, stored)
        base = design_base_state(args.design, model)
    print(machine())
    state = design.initial_state(x, solver.speed, base)
    bare_sim = ReflexSimulation(model, timestep=0.002)

    def bare() -> float:
        """Seconds for 2500 bare mj_step (5 s) of the same model from the same state (no muscles: it falls)."""
        m, d = bare_sim.view.model, bare_sim.sim.data
        bare_sim.sim.reset(state["q"], state["qdot"])
        t = time.perf_counter()
        for _ in range(2500):
            mujoco.mj_step(m, d)
        return time.perf_counter() - t

    bare()
    rates = {}
    res2 = None
    for dt, dur in ((0.002, 10.0), (0.001, 10.0)):
        sim = ReflexSimulation(model, timestep=dt)
        ctrl = ReflexController.for_model(model, timestep=dt, params=design.controller_params(x))
        ctrl.target_speed = solver.speed  # as the fitness sets it (the foot-placement feedback's target)
        sim.run(ctrl, duration=0.05, initial_state=state)  # warm-up (Numba loads its cache)
        times, bares, pairs, res = [], [], [], None
        for _ in range(args.repeat):
            b0 = bare() if dt == 0.002 else 0.0
            t = time.perf_counter()
            res = sim.run(ctrl, duration=dur, initial_state=state)
            times.append(time.perf_counter() - t)
            if dt == 0.002:
                b1 = bare()
                bares += [b0, b1]
                pairs.append((res.time_reached / times[-1]) / (5.0 / (0.5 * (b0 + b1))))
        best, med = min(times), float(np.median(times))
        steps = len(res.time)
        rates[dt] = (res.time_reached / best, res.time_reached / med)
        print(f"compiled dt={dt * 1e3:.0f} ms: {res.status}, {res.time_reached:.1f} s simulated; "
              f"real-time factor best {rates[dt][0]:6.1f} ({best / steps * 1e6:.2f} us/step), "
              f"median {rates[dt][1]:6.1f} ({med / steps * 1e6:.2f} us/step) of {len(times)} runs")
        if dt == 0.002:
            res2 = res
            b_best, b_med = 5.0 / min(bares), 5.0 / float(np.median(bares))
            print(f"bare mj_step dt=2 ms (model falls, no muscles): best {min(bares) / 2500 * 1e6:.2f} us/step "
                  f"-> real-time factor {b_best:6.1f}, median {b_med:6.1f} of {len(bares)} runs")
            print(f"ratio compiled / bare mj_step at 2 ms: best / best {rates[dt][0] / b_best:.3f}; "
                  f"each run against the bare runs just before and after it: median {np.median(pairs):.3f} "
                  f"(min {min(pairs):.3f}, max {max(pairs):.3f})")
    print("targets: real-time factor >= 150 at 2 ms on one core, controller included; ratio >= 0.8")
    compliant_rtf(model, design, x, state, args.repeat)
    if args.profile:
        profile(model, res2, design.controller_params(x))


def compliant_rtf(model, design, x, state, repeat: int) -> None:
    """The same design and initial posture with compliant tendons (``tendons = "compliant"``), at 2 ms.

    The design was optimised for rigid tendons: with compliant ones it falls after about
    1 s, so the figure is over the first ``1.0`` s (simulated time per wall second).
    """
    from paretogait_plugins.solvers.reflex.controller import ReflexController
    from paretogait_plugins.solvers.reflex.simulate import ReflexSimulation

    if "tendons" not in model.param_names():
        return
    comp = type(model)(**{**model.get_params(), "tendons": "compliant"})
    init = {k: v for k, v in state.items() if k != "s"}  # the tendon forces from the model's equilibrium
    sim = ReflexSimulation(comp, timestep=0.002)
    ctrl = ReflexController.for_model(comp, timestep=0.002, params=design.controller_params(x))
    sim.run(ctrl, duration=0.05, initial_state=init)  # warm-up
    times, res = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        res = sim.run(ctrl, duration=1.0, initial_state=init)
        times.append(time.perf_counter() - t)
    steps = len(res.time)
    best, med = min(times), float(np.median(times))
    print(f"compliant tendons dt=2 ms (linearly implicit tendon-force step): {res.status}, "
          f"{res.time_reached:.2f} s simulated; real-time factor best {res.time_reached / best:6.1f} "
          f"({best / steps * 1e6:.2f} us/step), median {res.time_reached / med:6.1f} of {len(times)} runs")


def profile(model, res, params) -> None:
    """Cost per call of the parts of a step, in compiled loops over the recorded walking states."""
    from numba import njit
    from paretogait_plugins.solvers.reflex.controller import ReflexController
    from paretogait_plugins.solvers.reflex.kernel import MJ_STEP, controller_step
    from paretogait_plugins.solvers.reflex.simulate import ReflexSimulation

    from paretogait.codegen import call_flat, call_ptr2

    @njit(cache=False)
    def loop_flat(addr, X, Y):
        for k in range(X.shape[0]):
            call_flat(addr, X[k], Y[k])

    @njit(cache=False)
    def loop_ctrl(F, L, Q, QD, G, D, C, e, et):
        for k in range(F.shape[0]):
            controller_step(F[k], L[k], Q[k], QD[k], G[k], D[k], C, e, et)

    @njit(cache=False)
    def loop_step(f1, f2, mp, dp, n):
        for _ in range(n):
            call_ptr2(f1, mp, dp)
            call_ptr2(f2, mp, dp)

    step = model.forward_step()
    n = len(res.time)
    f, g = step.forces, step.activation
    Xf = np.zeros((n, f.n_in))
    for name, arr in (("q", res.q), ("qdot", res.qdot), ("a", res.a), ("s", res.s)):
        Xf[:, f.inputs[name][0]:f.inputs[name][0] + arr.shape[1]] = arr
    Xg = np.zeros((n, g.n_in))
    for name, arr in (("e", res.e), ("a", res.a)):
        Xg[:, g.inputs[name][0]:g.inputs[name][0] + arr.shape[1]] = arr
    Yf, Yg = np.zeros((n, f.n_out)), np.zeros((n, g.n_out))
    lM = Yf[:, f.outputs["lMtilde"][0]:f.outputs["lMtilde"][0] + res.a.shape[1]]
    ctrl = ReflexController.for_model(model, timestep=0.002, params=params)
    G = np.ascontiguousarray(np.stack([res.grf_r[:, 1], res.grf_l[:, 1]], axis=1))
    D = np.zeros((n, 2))
    e, et = np.zeros(res.a.shape[1]), np.zeros(res.e_torque.shape[1])
    sim = ReflexSimulation(model, timestep=0.002)
    m, d = sim.view.model, sim.sim.data
    parts = {
        "forces (tau_applied, F, lMtilde)": lambda: loop_flat(f.address, Xf, Yf),
        "activation (adot)": lambda: loop_flat(g.address, Xg, Yg),
        "controller_step": lambda: loop_ctrl(np.ascontiguousarray(res.F), np.ascontiguousarray(lM), res.q, res.qdot,
                                             G, D, ctrl.kernel_arrays(), e, et),
        "mj_step1 + mj_step2 (falling model)": lambda: (sim.sim.reset(res.q[0], res.qdot[0]),
                                                        loop_step(MJ_STEP[0], MJ_STEP[1], m._address, d._address, n)),
    }
    print(f"profile over {n} recorded states (best of 5):")
    for label, fn in parts.items():
        fn()
        best = min(_timed(fn) for _ in range(5))
        print(f"  {label:38s} {best / n * 1e6:6.3f} us/call")


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def walk(args: argparse.Namespace) -> None:
    from paretogait_plugins.solvers.reflex.optimize import optimize, walking_criterion

    built = build(args.study)
    solver = built.solver
    built.search.start(built.n_obj, args.seed)
    w = np.asarray(built.search.ask()[0], dtype=float)
    settings = solver.fitness_settings()
    print(machine())
    print(f"study {args.study}: speed {settings.speed} m/s, {settings.duration} s, dt {settings.timestep} s, "
          f"weights {w.tolist()}, {args.workers} workers, seed {args.seed}")

    def progress(row: dict[str, float]) -> None:
        if int(row["generation"]) % 20 == 0:
            print(f"  gen {int(row['generation']):4d} best {row['best_fitness']:.3f} t {row['time_reached']:.2f} s "
                  f"v {row['speed_first']:.2f}/{row['speed_second']:.2f} m/s  {row['wall_time']:.0f} s", flush=True)

    t = time.perf_counter()
    res = optimize(built.problem, w, settings, x0=solver.design(built.problem.model).space.default,
                   sigma0=args.sigma0, max_generations=args.max_generations, seed=args.seed, workers=args.workers,
                   stop_when=lambda s: walking_criterion(s, settings.speed, float(solver.speed_tolerance)),
                   progress=progress)
    wall = time.perf_counter() - t
    s = res.score
    print(f"stop: {res.stop}; best: {s.status}, {s.time_reached:.1f} s, speeds {s.speed_first:.3f}/"
          f"{s.speed_second:.3f} m/s")
    print(f"time to the walking criterion: {wall:.0f} s ({wall / 60:.1f} min), {res.generations} generations, "
          f"{res.evaluations} simulations (target < 30 min on two cores)"
          if res.stop == "criterion" else f"criterion NOT reached in {wall:.0f} s ({res.generations} generations)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="part", required=True)
    a = sub.add_parser("rtf")
    a.add_argument("--study", type=Path, default=ROOT / "studies" / "walking_reflex.toml")
    a.add_argument("--design", type=Path, default=None, help="default: the study's initial design")
    a.add_argument("--repeat", type=int, default=15, help="runs per compiled figure (best and median printed)")
    a.add_argument("--profile", action="store_true", help="also time the parts of a step")
    b = sub.add_parser("walk")
    b.add_argument("--study", type=Path, default=ROOT / "studies" / "walking_reflex.toml")
    b.add_argument("--workers", type=int, default=2)
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--sigma0", type=float, default=0.1)
    b.add_argument("--max-generations", type=int, default=800)
    args = ap.parse_args()
    rtf(args) if args.part == "rtf" else walk(args)


if __name__ == "__main__":
    main()
