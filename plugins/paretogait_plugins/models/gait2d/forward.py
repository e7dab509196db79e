"""gait2d's forward force step: the CasADi view's own functions, compiled to C for forward simulation.

The forward simulation (MuJoCo integrates the skeleton and the contacts)
needs, per time step, what MuJoCo does not model: the muscle and passive
joint torques, the muscle forces and the fibre lengths the controller
senses, and the muscle state derivative.  They are **the CasADi view's
functions**, called by name and composed here, then generated as C and
compiled once per model (:func:`paretogait.codegen.compile_function`, cached
on disk by the hash of the generated code): there is no second
implementation of the muscle physics, and a change of a muscle parameter or
equation reaches collocation and forward simulation alike.

``forces(q, qdot, a, s) -> (tau_applied[nq], F[nm], lMtilde[nm])``
    ``tau_applied = R^T F + tau_passive`` in the model's coordinate order
    (``forward_forces``), ``lMtilde`` from ``muscle_forces``; ``s`` the extra
    muscle states (compliant tendons: F~T; size 0 with rigid tendons).
``activation(e, a) -> (adot[nm])``
    the activation dynamics (``activation_dynamics``); the simulation
    advances ``a`` with it (explicit Euler at MuJoCo's time step).
``muscle_state(q, qdot, a, s, dt) -> (sdot[ns])``
    ``muscle_state_step``: the rate of one linearly implicit Euler step of
    the explicit tendon dynamics (stable at 2 ms); the simulation sets
    ``s <- s + dt sdot``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["ForwardStep", "forward_step", "forward_step_functions"]


def forward_step_functions(view: Any) -> dict[str, Any]:
    """The two ``casadi.Function`` objects of the forward step (see the module docstring), built from ``view``."""
    import casadi as ca

    fns = view.functions
    nq, nm = view.nq, view.nm
    n_s = fns["muscle_state_dynamics"].numel_out(0)
    q, qdot, a, e = ca.SX.sym("q", nq), ca.SX.sym("qdot", nq), ca.SX.sym("a", nm), ca.SX.sym("e", nm)
    s, dt = ca.SX.sym("s", n_s), ca.SX.sym("dt")
    ff = fns["forward_forces"](q=q, qdot=qdot, a=a, s=s)
    mf = fns["muscle_forces"](q=q, qdot=qdot, a=a, s=s, sdot=ca.SX.zeros(n_s))  # lMtilde needs no sdot
    forces = ca.Function(
        "gait2d_forces", [q, qdot, a, s], [ff["tau_applied"], ff["F"], mf["lMtilde"]],
        ["q", "qdot", "a", "s"], ["tau_applied", "F", "lMtilde"],
    )
    act = fns["activation_dynamics"](e=e, a=a)
    activation = ca.Function("gait2d_activation", [e, a], [act["adot"]], ["e", "a"], ["adot"])
    st = fns["muscle_state_step"](q=q, qdot=qdot, a=a, s=s, dt=dt)["sdot"]
    muscle_state = ca.Function("gait2d_muscle_state", [q, qdot, a, s, dt], [st],
                               ["q", "qdot", "a", "s", "dt"], ["sdot"])
    return {"forces": forces, "activation": activation, "muscle_state": muscle_state}


@dataclass(frozen=True)
class ForwardStep:
    """The compiled forward step: :class:`paretogait.codegen.CompiledFunction` objects ``forces``,
    ``activation`` and ``muscle_state``."""

    forces: Any
    activation: Any
    muscle_state: Any


def forward_step(view: Any) -> ForwardStep:
    """Compile (or load from the cache) the forward step of the CasADi view ``view``; kept on ``view``."""
    step = getattr(view, "forward_step_", None)
    if step is None:
        from paretogait.codegen import compile_function

        f = forward_step_functions(view)
        step = view.forward_step_ = ForwardStep(compile_function(f["forces"]), compile_function(f["activation"]),
                                                compile_function(f["muscle_state"]))
    return step
