"""Forward simulation of a gait model (its forward view) driven by the reflex controller.

The model is seen through the contract of :mod:`paretogait.interfaces`
(``model.layout()``, ``model.forward_view()``); no coordinate, body or
sensor is named here.

:func:`simulate` never raises once the simulation has started: it stops early
and reports a status instead,

* ``"completed"``: ran the full ``duration``;
* ``"fall_pelvis_height"``: the floating base's vertical coordinate below ``min_pelvis_height`` (m);
* ``"fall_trunk_angle"``: ``|base orientation + lumbar|`` above ``max_trunk_angle`` (rad);
* ``"numerical_nan"``: a non-finite q, qdot or muscle activation (also a non-finite initial state);
* ``"numerical_warning"``: MuJoCo raised a warning (bad qacc/qpos/qvel, e.g. its
  automatic reset after divergence; contact/constraint buffer full);
* ``"error"``: any other exception in the loop (message in ``result.message``).

Invalid *inputs* (a controller parameter out of bounds, a muscle the law
table does not cover) raise before the simulation starts, with an error
naming the parameter / muscle.

The loop is the compiled kernel (:mod:`.kernel`): MuJoCo, the model's own
forces and activation dynamics (its CasADi view compiled to C,
the forward view's ``forward_step()``) and the controller (:func:`.kernel.controller_step`,
the only implementation of the control law) in one call.  For debugging, the
same loop runs as plain Python with ``NUMBA_DISABLE_JIT=1``.

Timing conventions.  At step k the controller reads the state at ``t_k``
(q, qdot, fibre lengths, the muscle forces computed from them and the
activations at ``t_k``) and the contact forces of MuJoCo's last constraint
solve (the previous step): a lag of one step (1-2 ms), small against the
5-20 ms neural delays.  The arrays hold the state at ``t_k`` and the
excitations applied over ``[t_k, t_k+1)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .controller import ReflexController

__all__ = ["ReflexSimulation", "SimulationResult", "default_initial_state", "simulate"]

STATUSES = (
    "completed",
    "fall_pelvis_height",
    "fall_trunk_angle",
    "numerical_nan",
    "numerical_warning",
    "error",
)


@dataclass
class SimulationResult:
    """Trajectory-like arrays (one row per completed step) and the outcome."""

    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    a: np.ndarray
    e: np.ndarray
    a_torque: np.ndarray
    e_torque: np.ndarray
    F: np.ndarray
    grf_r: np.ndarray
    grf_l: np.ndarray
    fsm_state: np.ndarray
    status: str
    time_reached: float
    distance: float
    message: str = ""
    coordinate_names: list[str] = field(default_factory=list)
    muscle_names: list[str] = field(default_factory=list)
    torque_actuator_names: list[str] = field(default_factory=list)
    #: the model's extra muscle states (compliant tendons: F~T) and the rate of their step, one row per step
    s: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    sdot: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    @property
    def mean_speed(self) -> float:
        return self.distance / self.time_reached if self.time_reached > 0 else 0.0


def default_initial_state(model: Any, *, speed: float = 1.3) -> dict[str, np.ndarray]:
    """The model's ``mid_stride`` posture with the lowest contact point 2 mm above the ground.

    Returns ``{"q", "qdot", "a", "a_torque", "s"}`` in the layout's coordinate / muscle order;
    the floating base moves forward at ``speed`` (m/s); ``s``, the extra muscle states, from
    the model's ``muscle_state_initial``.
    """
    lay = model.layout()
    q = lay.posture("mid_stride")
    place_on_ground(model, q)
    qdot = np.zeros(lay.nq)
    qdot[lay.index(lay.base.forward)] = speed
    a = np.full(lay.nm, 0.05)
    return {"q": q, "qdot": qdot, "a": a, "a_torque": np.zeros(lay.na),
            "s": initial_muscle_state(model, q, qdot, a)}


def initial_muscle_state(model: Any, q: np.ndarray, qdot: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The model's extra muscle states consistent with ``(q, qdot, a)`` (``muscle_state_initial``; size 0 without)."""
    if model.layout().ns == 0:
        return np.zeros(0)
    f = model.casadi_view().functions["muscle_state_initial"]
    return np.asarray(f(q=q, qdot=qdot, a=a)["s"], dtype=float).ravel()


def place_on_ground(model: Any, q: np.ndarray, clearance: float = 0.002) -> np.ndarray:
    """Set the base height in ``q`` (in place) so that the lowest contact point is ``clearance`` (m) up."""
    lay = model.layout()
    iv = lay.index(lay.base.vertical)
    q[iv] = 0.0
    c = model.casadi_view().functions["kinematics"](q=q)["clearance"]
    q[iv] = -float(np.min(np.asarray(c))) + clearance
    return q


def _initial(state: Mapping[str, Any], model: Any) -> tuple[np.ndarray, np.ndarray, Any, Any, np.ndarray]:
    """``(q, qdot, a, a_torque, s)`` of an initial state; ``s`` (extra muscle states) from the
    model's ``muscle_state_initial`` when the state has none."""
    lay = model.layout()
    nq = lay.nq
    q0 = np.asarray(state["q"], dtype=float)
    qd0 = np.asarray(state.get("qdot", np.zeros(nq)), dtype=float)
    if q0.shape != (nq,) or qd0.shape != (nq,):
        raise ValueError(f"initial q and qdot must have {nq} entries; got {q0.shape} and {qd0.shape}")
    if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(qd0))):
        raise FloatingPointError("non-finite initial state")
    a0 = state.get("a")
    s0 = state.get("s")
    if s0 is None or np.asarray(s0).size != lay.ns:
        a_eff = np.full(lay.nm, 0.01) if a0 is None else np.asarray(a0, dtype=float)
        s0 = initial_muscle_state(model, q0, qd0, a_eff)
    return q0, qd0, a0, state.get("a_torque"), np.asarray(s0, dtype=float)


class _Buffers:
    """Preallocated per-step output arrays (one row per step)."""

    def __init__(self, n: int, nq: int, nm: int, na: int, ns: int = 0) -> None:
        self.steps = 0  # rows filled
        self.S, self.SD = np.zeros((n, ns)), np.zeros((n, ns))
        self.Q, self.QD = np.zeros((n, nq)), np.zeros((n, nq))
        self.A, self.E, self.F = np.zeros((n, nm)), np.zeros((n, nm)), np.zeros((n, nm))
        self.AT, self.ET = np.zeros((n, na)), np.zeros((n, na))
        self.GRF = np.zeros((n, 2, 2))
        self.ST = np.zeros((n, 2), dtype=np.int64)

    def result(self, rs: ReflexSimulation, steps: int, dt: float, status: str, message: str) -> SimulationResult:
        i_tx = rs.i_forward
        Qs = self.Q[:steps]
        distance = float(Qs[-1, i_tx] - Qs[0, i_tx]) if steps else 0.0
        return SimulationResult(
            time=np.arange(steps) * dt,
            q=Qs,
            qdot=self.QD[:steps],
            a=self.A[:steps],
            e=self.E[:steps],
            a_torque=self.AT[:steps],
            e_torque=self.ET[:steps],
            F=self.F[:steps],
            grf_r=self.GRF[:steps, 0],
            grf_l=self.GRF[:steps, 1],
            fsm_state=self.ST[:steps],
            status=status,
            time_reached=steps * dt,
            distance=distance if math.isfinite(distance) else 0.0,
            message=message,
            coordinate_names=list(rs.coordinate_names),
            muscle_names=list(rs.muscle_names),
            torque_actuator_names=list(rs.torque_names),
            s=self.S[:steps],
            sdot=self.SD[:steps],
        )


def _step_layout(step: Any) -> tuple[np.ndarray, np.ndarray]:
    """Addresses (``mj_step1``, ``mj_step2``, forces, activation, muscle state) and flat layout of the
    model's force step (see :func:`.kernel.run_kernel`)."""
    from .kernel import MJ_STEP

    f, g, h = step.forces, step.activation, step.muscle_state
    try:
        lay = [f.n_in, f.n_out, f.inputs["q"][0], f.inputs["qdot"][0], f.inputs["a"][0],
               f.outputs["tau_applied"][0], f.outputs["F"][0], f.outputs["lMtilde"][0], f.inputs["s"][0],
               g.n_in, g.n_out, g.inputs["e"][0], g.inputs["a"][0], g.outputs["adot"][0],
               h.n_in, h.n_out, h.inputs["q"][0], h.inputs["qdot"][0], h.inputs["a"][0], h.inputs["s"][0],
               h.inputs["dt"][0], h.outputs["sdot"][0]]
    except KeyError as exc:
        raise ValueError(f"the model's forward step lacks the input or output {exc}") from None
    fns = np.array([MJ_STEP[0], MJ_STEP[1], f.address, g.address, h.address], dtype=np.int64)
    return fns, np.array(lay, dtype=np.int64)


class ReflexSimulation:
    """A reusable MuJoCo simulator + sensor functions for one model and time step.

    ``timestep`` other than the parameter file's builds a private MuJoCo view
    (the model's cached view is never modified).
    """

    def __init__(self, model: Any, *, timestep: float | None = None) -> None:
        import mujoco

        self.model = model
        self.view = model.forward_view(timestep=timestep)
        self.timestep = float(self.view.model.opt.timestep)
        lay = model.layout()
        self.layout = lay
        self.coordinate_names = lay.coordinate_names
        self.muscle_names = list(lay.muscles)
        self.torque_names = list(lay.torque_actuators)
        nq, nm = lay.nq, lay.nm
        self.nq, self.nm, self.ns = nq, nm, lay.ns
        base = lay.base
        self.i_forward, self.i_vertical = lay.index(base.forward), lay.index(base.vertical)
        # the trunk angle the fall check reads: base orientation + lumbar extension
        self.i_trunk = (lay.index(base.orientation), lay.index(lay.joints["lumbar"]))
        qadr, vadr = np.asarray(self.view.qpos_address), np.asarray(self.view.qvel_address)
        self._ours = np.flatnonzero(qadr >= 0).astype(np.intp)
        self._qpos_idx = qadr[self._ours].astype(np.intp)
        self._dof_idx = vadr[self._ours].astype(np.intp)
        self._foot = np.asarray(self.view.foot_bodies, dtype=np.intp)
        self._root = int(self.view.root_body)
        # geom id -> side index (0: the layout's first side) / -1
        self._geom_side = np.asarray(self.view.contact_geom_side, dtype=np.intp)
        self.sim = self.view.simulator()
        self._f6 = np.zeros(6)
        self._mj_contact_force = mujoco.mj_contactForce
        W = mujoco.mjtWarning
        self._warnings = [
            int(W.mjWARN_BADQACC),
            int(W.mjWARN_BADQPOS),
            int(W.mjWARN_BADQVEL),
            int(W.mjWARN_BADCTRL),
            int(W.mjWARN_CONTACTFULL),
            int(W.mjWARN_CNSTRFULL),
        ]
        self._warning_names = {int(w): W(w).name for w in self._warnings}
        self._warnings = np.array(self._warnings, dtype=np.intp)
        # the forward view's compiled force step (paretogait.interfaces.ForwardStep) and the kernel's index table
        self._forward = self.view.forward_step()
        self._fns, self._lay = _step_layout(self._forward)
        qadr = np.where(qadr >= 0, qadr, 0).astype(np.int64)
        vadr = np.where(vadr >= 0, vadr, 0).astype(np.int64)
        sensors = np.asarray(self.view.contact_sensors, dtype=np.int64)
        sadr = int(sensors[0])
        if int(sensors[1]) != sadr + 3:
            raise RuntimeError("forward view: the two foot contact sensors are not adjacent")
        self._idx = np.concatenate(
            [
                qadr,
                vadr,
                [self.i_forward, self.i_vertical, *self.i_trunk],
                self._foot,
                [self._root, sadr],
            ]
        ).astype(np.int64)

    # ------------------------------------------------------------ sensors
    def foot_grf(self, out: np.ndarray) -> np.ndarray:
        """World-frame GRF [[Fx_r, Fy_r], [Fx_l, Fy_l]] (N) on the feet into ``out`` (2x2)."""
        d = self.sim.data
        out[:] = 0.0
        side = self._geom_side
        f6 = self._f6
        for i in range(d.ncon):
            con = d.contact[i]
            g1, g2 = con.geom1, con.geom2
            s = side[g1]
            sign = -1.0
            if s < 0:
                s = side[g2]
                sign = 1.0
                if s < 0:
                    continue
            self._mj_contact_force(self.view.model, d, i, f6)
            fr = con.frame  # rows: normal, tangent1, tangent2 (world frame)
            out[s, 0] += sign * (fr[0] * f6[0] + fr[3] * f6[1] + fr[6] * f6[2])
            out[s, 1] += sign * (fr[2] * f6[0] + fr[5] * f6[1] + fr[8] * f6[2])
        return out

    def warning_counts(self) -> np.ndarray:
        return self.sim.data.warning.number[self._warnings]

    # ------------------------------------------------------------ run
    def run(
        self,
        controller: ReflexController,
        *,
        duration: float,
        initial_state: Mapping[str, Any],
        min_pelvis_height: float = 0.6,
        max_trunk_angle: float = 1.0,
    ) -> SimulationResult:
        """Run ``controller`` from ``initial_state`` for ``duration`` s; never raises (see the module doc)."""
        dt = self.timestep
        n = round(duration / dt)
        out = _Buffers(n, self.nq, self.nm, len(self.torque_names), self.ns)
        loop = self._loop_compiled
        status, message = "completed", ""
        with np.errstate(all="ignore"):  # divergence is reported as a status, not as NumPy warnings
            try:
                q0, qd0, a0, at0, s0 = _initial(initial_state, self.model)
                self.sim.reset(q0, qd0, a0, at0, s0)
                status, message = loop(controller, n, out, min_pelvis_height, max_trunk_angle,
                                       self.warning_counts().copy())
            except FloatingPointError as exc:
                status, message, out.steps = "numerical_nan", str(exc), 0
            except Exception as exc:  # noqa: BLE001 - never raise from the simulation loop
                status, message = "error", f"{type(exc).__name__}: {exc}"
        return out.result(self, out.steps, dt, status, message)

    def _loop_compiled(
        self, controller: ReflexController, n: int, out: _Buffers, min_pelvis_height: float,
        max_trunk_angle: float, w0: np.ndarray,
    ) -> tuple[str, str]:
        """The Numba loop (:mod:`.kernel`); sets ``out.steps``, returns ``(status, message)``."""
        from .kernel import STATUS_CODES, run_kernel

        sim, d, m = self.sim, self.sim.data, self.view.model
        a = np.array(sim.a, dtype=float)
        s = np.array(sim.s, dtype=float).reshape(self.ns)
        code, steps = run_kernel(
            m._address, d._address, n, self.timestep, d.qpos, d.qvel, d.qfrc_applied, d.ctrl, d.act, d.sensordata,
            d.xpos, d.subtree_com, self._idx, a, s, self._fns, self._lay, controller.kernel_arrays(),
            np.array([min_pelvis_height, max_trunk_angle], dtype=float),
            out.Q, out.QD, out.A, out.E, out.F, out.AT, out.ET, out.GRF, out.ST, out.S, out.SD,
        )
        sim.a = a
        sim.s = s
        out.steps = steps
        status, message = STATUS_CODES[code], ""
        w = self.warning_counts()
        if (w > w0).any():  # MuJoCo resets the state after a bad qacc/qpos/qvel: drop that row
            names = [self._warning_names[self._warnings[j]] for j in np.flatnonzero(w > w0)]
            status, message = "numerical_warning", f"MuJoCo warning(s) {names} near step {steps - 1}"
            out.steps = max(steps - 1, 0)
        elif status == "fall_pelvis_height":
            ty = d.qpos[self._idx[self.i_vertical]]
            message = f"{self.layout.base.vertical} {ty:.3f} m < {min_pelvis_height} m"
        elif status == "fall_trunk_angle":
            message = f"|trunk angle| > {max_trunk_angle} rad at step {steps - 1}"
        elif status == "numerical_nan":
            message = f"non-finite state after step {steps - 1}"
        return status, message


def simulate(
    model: Any,
    params: np.ndarray | Mapping[str, float] | None = None,
    *,
    duration: float,
    timestep: float | None = None,
    initial_state: Mapping[str, Any] | None = None,
    min_pelvis_height: float = 0.6,
    max_trunk_angle: float = 1.0,
    controller_options: Mapping[str, Any] | None = None,
    simulation: ReflexSimulation | None = None,
) -> tuple[SimulationResult, str]:
    """Simulate ``model`` (a :class:`~paretogait.interfaces.GaitModel`) under the reflex controller.

    ``params`` is the controller's design vector.

    ``params``: array in ``ReflexController.space.names`` order, a name -> value
    mapping over the defaults, or ``None`` (defaults).  ``timestep`` (s):
    ``None`` uses the parameter file's MuJoCo time step.  ``initial_state``:
    ``{"q", "qdot", "a", "a_torque"}`` (``None``: :func:`default_initial_state`).
    ``simulation``: a :class:`ReflexSimulation` to reuse (saves the view set-up).

    Returns ``(result, result.status)``.  Raises only for invalid inputs
    (parameter out of bounds, uncovered muscle), before simulating.
    """
    sim = simulation or ReflexSimulation(model, timestep=timestep)
    ctrl = ReflexController.for_model(model, timestep=sim.timestep, params=params, **dict(controller_options or {}))
    state = initial_state if initial_state is not None else default_initial_state(model)
    res = sim.run(
        ctrl,
        duration=duration,
        initial_state=state,
        min_pelvis_height=min_pelvis_height,
        max_trunk_angle=max_trunk_angle,
    )
    return res, res.status
