"""Timings of the gait2d views (run on demand: ``python tests/benchmarks/bench_gait2d.py``).

Prints: view build times, CasADi evaluation cost per collocation point
(``dynamics_residual`` and ``signals`` mapped over 50 points, and their
Jacobians), and the forward-simulation cost per MuJoCo step with the
documented muscle model against a bare ``mj_step``.
"""

from __future__ import annotations

import time

import numpy as np


def _per_call(f, n: int) -> float:
    start = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - start) / n


def main() -> None:
    import casadi as ca
    import mujoco
    from paretogait_plugins.models.gait2d import Gait2D

    model = Gait2D()
    t = time.perf_counter()
    view = model.casadi_view()
    print(f"casadi_view build: {time.perf_counter() - t:.3f} s")
    t = time.perf_counter()
    mv = model.mujoco_view()
    print(f"mujoco_view build: {time.perf_counter() - t:.3f} s")

    N = 50
    res = view.dynamics_residual.map(N)
    args = [np.random.default_rng(0).normal(size=(res.size1_in(i), N)) * 0.1 for i in range(res.n_in())]
    args[0][1] += 0.95
    print(f"dynamics_residual x{N}: {1e6 * _per_call(lambda: res(*args), 200):.0f} us")
    sym = [ca.MX.sym(f"x{i}", res.size1_in(i), N) for i in range(res.n_in())]
    jac = ca.Function("residual_jacobian", sym, [ca.jacobian(res(*sym), ca.vertcat(*[ca.vec(s) for s in sym]))])
    print(f"dynamics_residual x{N} Jacobian: {1e3 * _per_call(lambda: jac(*args), 20):.1f} ms")
    sig = view.signals.map(N)
    sargs = [np.zeros((sig.size1_in(i), N)) for i in range(sig.n_in())]
    print(f"signals x{N}: {1e6 * _per_call(lambda: sig(*sargs), 200):.0f} us")

    sim = mv.simulator()
    q0 = np.zeros(12)
    q0[1] = 0.95
    sim.reset(q0)
    e = np.full(18, 0.05)
    et = np.zeros(mv.model.nu)
    step = _per_call(lambda: sim.step(e, et), 2000)
    print(f"Simulator.step (muscles + passive + mj_step): {1e6 * step:.1f} us")
    q = np.zeros(12)
    a = np.full(18, 0.1)
    print(f"  forward_forces plain call: {1e6 * _per_call(lambda: view.forward_forces(q=q, qdot=q, a=a, s=np.zeros(0)), 2000):.1f} us")
    print(
        "  MujocoView.applied_forces (buffered): "
        f"{1e6 * _per_call(lambda: mv.applied_forces(sim.data.qpos, sim.data.qvel, a), 5000):.1f} us"
    )
    bare = _per_call(lambda: mujoco.mj_step(sim.model, sim.data), 5000)
    print(f"  bare mj_step: {1e6 * bare:.1f} us")
    dt = mv.model.opt.timestep
    print(f"real-time factor at dt = {dt * 1e3:.0f} ms: {dt / step:.0f}x (bare MuJoCo {dt / bare:.0f}x)")


if __name__ == "__main__":
    main()
