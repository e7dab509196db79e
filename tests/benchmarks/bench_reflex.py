"""Forward-simulation speed and CMA-ES time-to-walk of the reflex lower level (run on demand).

    # real-time factor, one core
    taskset -c 1 python tests/benchmarks/bench_reflex.py rtf [--design data/reflex/walking_1.3.json]
    # CMA-ES from the controller defaults to the walking criterion, two cores
    python tests/benchmarks/bench_reflex.py walk [--workers 2] [--seed 0] [--max-generations 800]

``rtf`` simulates the stored walking design for 10 s (the study's model,
controller included: muscle forces, reflex laws, MuJoCo) and prints the
real-time factor (simulated seconds per wall second) of the compiled loop at
1 ms and 2 ms (best and median of ``--repeat`` runs: on the 2-core virtual
machine the same run varies by up to 50 %), of the NumPy reference loop, and
of bare ``mj_step`` on the same model (no muscles, no controller), after a
warm-up (Numba's compilation excluded; it is cached on disk).

``walk`` runs CMA-ES (``studies/walking_reflex.toml``'s fitness, population
on ``--workers`` processes) from the controller's default parameters until
the best design walks the 10 s without falling with both half-run speeds
within 10 % of 1.3 m/s, and prints the wall time, generations and
simulations it took.

Targets printed beside the figures: RTF >= 150 (one core), < 30 min to walk.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import datetime  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def machine() -> str:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import mujoco
    import numba

    aff = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    return (f"{datetime.datetime.now().astimezone().isoformat(timespec='seconds')}; {cpu}; "
            f"{os.cpu_count()} cores, this process on {aff}; Python {platform.python_version()}, "
            f"MuJoCo {mujoco.__version__}, Numba {numba.__version__}")


def build(study: Path):  # noqa: ANN201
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
    if args.design is not None:
        from paretogait_plugins.solvers.reflex.solver import load_design

        stored = load_design(args.design, design.names)
        x = np.where(np.isnan(stored), design.space.default, stored)
    print(machine())
    state = design.initial_state(x, solver.speed)
    for engine, dt, dur in (("compiled", 0.002, 10.0), ("compiled", 0.001, 10.0), ("python", 0.002, 2.0)):
        sim = ReflexSimulation(model, timestep=dt, engine=engine)
        ctrl = ReflexController.for_model(model, timestep=dt, params=design.controller_params(x))
        sim.run(ctrl, duration=0.05, initial_state=state)  # warm-up (Numba loads its cache)
        times, res = [], None
        for _ in range(args.repeat if engine == "compiled" else 2):
            t = time.perf_counter()
            res = sim.run(ctrl, duration=dur, initial_state=state)
            times.append(time.perf_counter() - t)
        best, med = min(times), float(np.median(times))
        steps = len(res.time)
        print(f"{engine:8s} dt={dt * 1e3:.0f} ms: {res.status}, {res.time_reached:.1f} s simulated; "
              f"real-time factor best {res.time_reached / best:6.1f} ({best / steps * 1e6:.1f} us/step), "
              f"median {res.time_reached / med:6.1f} ({med / steps * 1e6:.1f} us/step) of {len(times)} runs")
    # bare MuJoCo on the same model and state (no muscle forces, no controller)
    sim = ReflexSimulation(model, timestep=0.002)
    m, d = sim.view.model, sim.sim.data
    for _ in range(2):
        sim.sim.reset(state["q"], state["qdot"])
        t = time.perf_counter()
        for _ in range(2000):
            mujoco.mj_step(m, d)
        el = time.perf_counter() - t
    print(f"bare mj_step dt=2 ms (model falls, no muscles): {el / 2000 * 1e6:.1f} us/step "
          f"-> real-time factor {4.0 / el:6.1f}")
    print("target: real-time factor >= 150 on one core, controller included")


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
