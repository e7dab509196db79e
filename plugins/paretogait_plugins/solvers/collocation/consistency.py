"""Forward re-simulation of a collocated solution (an independent check).

The collocation treats ``qddot`` as a control and imposes the inverse
dynamics as constraints.  Here the same model runs the other way: explicit
forward dynamics ``qddot = M(q)^-1 (tau + tau_contact - bias)`` driven by the
optimal excitations (linear between mesh nodes, as the trapezoidal scheme
assumes), integrated by CVODES from the optimal initial state.  If the
transcription were wrong (a sign in the defects, a mis-scaled state), the
re-simulated trajectory would leave the collocated one at once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["forward_dynamics_function", "resimulate"]


def forward_dynamics_function(model: Any) -> Any:
    """``f(x, e, e_torque) -> xdot`` with explicit skeleton dynamics (and the explicit form of the
    model's extra muscle states, ``muscle_state_dynamics``)."""
    import casadi as ca

    fns = model.casadi_view().functions
    lay = model.layout()
    nq, nm, na, ns = lay.nq, lay.nm, lay.na, lay.ns
    x = ca.SX.sym("x", 2 * nq + nm + na + ns)
    e = ca.SX.sym("e", nm)
    et = ca.SX.sym("e_torque", na)
    q, qdot = x[:nq], x[nq : 2 * nq]
    a, at, s = x[2 * nq : 2 * nq + nm], x[2 * nq + nm : 2 * nq + nm + na], x[2 * nq + nm + na :]
    tau = fns["joint_torques"](q=q, qdot=qdot, a=a, a_torque=at, s=s)["tau"]
    tau_contact = fns["contact"](q=q, qdot=qdot)["tau_contact"]
    M = fns["mass_matrix"](q=q)["M"]
    bias = fns["bias_forces"](q=q, qdot=qdot)["bias"]
    qddot = ca.solve(M, tau + tau_contact - bias)
    xdot = ca.vertcat(qdot, qddot, fns["activation_dynamics"](e=e, a=a)["adot"],
                      fns["torque_activation_dynamics"](e_torque=et, a_torque=at)["a_torque_dot"],
                      fns["muscle_state_dynamics"](q=q, qdot=qdot, a=a, s=s)["sdot"])
    return ca.Function("forward", [x, e, et], [xdot], ["x", "e", "e_torque"], ["xdot"])


def resimulate(model: Any, X: np.ndarray, U: np.ndarray, T: float, *,
               restart: bool = False, rtol: float = 1e-8,
               Um: np.ndarray | None = None) -> np.ndarray:
    """States at the mesh nodes from forward integration of the controls in ``U``.

    With ``restart``, every interval starts again from the collocated node (a
    one-step check of the defects); otherwise the whole half cycle runs from
    ``X[:, 0]``.  ``Um`` (Hermite-Simpson midpoint controls) makes the
    controls linear node -> midpoint -> node instead of node -> node.
    """
    import casadi as ca

    lay = model.layout()
    nq, nm, na = lay.nq, lay.nm, lay.na
    f = forward_dynamics_function(model)
    N = X.shape[1] - 1
    h = T / N if Um is None else T / (2 * N)
    x = ca.SX.sym("x", X.shape[0])
    u0 = ca.SX.sym("u0", nm + na)
    u1 = ca.SX.sym("u1", nm + na)
    s = ca.SX.sym("s")  # time within the interval, in [0, h]
    u = u0 + (u1 - u0) * s / h
    ode = {"x": ca.vertcat(x, s), "p": ca.vertcat(u0, u1),
           "ode": ca.vertcat(f(x, u[:nm], u[nm:]), 1.0)}
    integ = ca.integrator("resim", "cvodes", ode, 0.0, h,
                          {"reltol": rtol, "abstol": rtol, "max_num_steps": 100000})
    exc = U[nq : nq + nm + na, :]  # excitations (the muscle-state rates follow from the states)
    out = np.zeros_like(X)
    out[:, 0] = X[:, 0]
    xk = X[:, 0]
    for k in range(N):
        xk = X[:, k] if restart else xk
        if Um is None:
            pieces = [(exc[:, k], exc[:, k + 1])]
        else:
            mid = Um[nq : nq + nm + na, k]
            pieces = [(exc[:, k], mid), (mid, exc[:, k + 1])]
        for a, b in pieces:
            res = integ(x0=np.append(xk, 0.0), p=np.concatenate([a, b]))
            xk = np.asarray(res["xf"]).ravel()[:-1]
        out[:, k + 1] = xk
    return out
