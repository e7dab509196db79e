"""The plugin families of paretogait, in one place.

Every family is an abstract class in template-method style: the public method
(``solve``, ``evaluate``, ``ask``...) validates its inputs and outputs and does
the bookkeeping; a plugin overrides one underscored method (``_solve``...).

Rules every plugin follows (checked by the registry when it loads a plugin):

* The constructor takes keyword-only settings, stores them under attributes of
  the same name and does nothing else: no I/O, no solving, no graph building.
  State built later ends in ``_`` (``self.functions_``).
* No ``*args``/``**kwargs``: the registry reads a plugin's parameters from its
  signature, so that a typo in a study file is an error.
* Plugin instances are picklable (they travel to worker processes); lazily
  built state is dropped by ``__getstate__`` and rebuilt on first use.

Thread safety: none of the base classes is thread safe; the study runner gives
every worker its own copies.
"""

from __future__ import annotations

import inspect
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Protocol, runtime_checkable

import numpy as np

from paretogait.errors import InputError
from paretogait.records import SolveResult, Trajectory

__all__ = [
    "CASADI_FUNCTIONS",
    "FAMILIES",
    "FORWARD_STEP_FUNCTIONS",
    "CasadiView",
    "CompiledStepFunction",
    "FloatingBase",
    "ForwardStep",
    "ForwardView",
    "GaitModel",
    "Layout",
    "Metric",
    "MirrorMap",
    "Model",
    "Normalization",
    "Objective",
    "Plugin",
    "Problem",
    "ReferenceMap",
    "Scalarization",
    "Search",
    "Side",
    "SignalInfo",
    "Solver",
    "Variable",
    "check_casadi_view",
    "check_forward_step",
    "check_weights",
]

#: Plugin families: entry-point group suffix -> required underscored method.
FAMILIES: dict[str, str] = {
    "models": "_signals",
    "objectives": "_integrand",
    "scalarizations": "_formulate",
    "solvers": "_solve",
    "searches": "_ask",
    "metrics": "_evaluate",
}


class Plugin(ABC):
    """Common base of every plugin.

    ``plugin_name`` is the entry-point name the registry loaded the class
    under; ``get_params`` returns the constructor settings (read from the
    signature), which is what the study store records for every plugin.
    """

    family: ClassVar[str] = ""
    plugin_name: ClassVar[str] = ""

    @classmethod
    def param_names(cls) -> list[str]:
        """Names of the keyword-only constructor parameters."""
        sig = inspect.signature(cls.__init__)
        return [p.name for p in sig.parameters.values() if p.name != "self"]

    @classmethod
    def example_params(cls) -> dict[str, Any]:
        """Settings that make a valid instance, for the conformance suites.

        Plugins whose constructor has required settings override this.
        """
        return {}

    @classmethod
    def check_settings(cls, settings: Mapping[str, Any]) -> None:
        """Rules between settings that no single ``Annotated`` constraint can say.

        Called by the settings validation (``registry.create``, study files)
        after every setting passed its own constraint, with all settings
        (given ones and defaults); raise :class:`ValueError` naming the
        setting.  The default accepts everything.
        """

    def get_params(self) -> dict[str, Any]:
        """Constructor settings of this instance (by attribute of the same name)."""
        return {name: getattr(self, name) for name in self.param_names()}

    def __getstate__(self) -> dict[str, Any]:
        # Drop lazily built state (names ending in "_"): CasADi functions,
        # MuJoCo models... are rebuilt in the process that unpickles.
        return {k: v for k, v in self.__dict__.items() if not k.endswith("_")}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"


# --------------------------------------------------------------------- models
@dataclass(frozen=True)
class SignalInfo:
    """A named model signal that objectives and metrics may use.

    ``labels`` names the channels (e.g. muscle names); ``size == len(labels)``.
    """

    name: str
    unit: str
    labels: tuple[str, ...]
    description: str = ""

    @property
    def size(self) -> int:
        return len(self.labels)


@dataclass(frozen=True)
class ReferenceMap:
    """How a reference quantity (``hip_flexion``, ``grf_vertical``...) maps to a model signal.

    ``model_value = scale * reference_value + offset`` after converting the
    reference to ``unit``; ``channel`` is the label inside ``signal``.
    """

    quantity: str
    signal: str
    channel: str
    unit: str
    scale: float = 1.0
    offset: float = 0.0


class Model(Plugin):
    """A model: named signals, capabilities and the views solvers need.

    Call order: the constructor stores settings; ``signals()`` may be called
    at any time and must not build heavy views; views (``casadi_view()``,
    ``mujoco_view()`` for models that declare those capabilities) are built
    lazily and cached in attributes ending in ``_``.
    """

    family = "models"
    #: What the model offers to solvers, e.g. ``{"casadi", "mujoco"}``.
    capabilities: ClassVar[frozenset[str]] = frozenset()

    def signals(self) -> dict[str, SignalInfo]:
        """Named signals this model provides, by name."""
        sig = self._signals()
        for name, info in sig.items():
            if name != info.name:
                raise TypeError(f"model {self.plugin_name!r}: signal key {name!r} != {info.name!r}")
        return dict(sig)

    @abstractmethod
    def _signals(self) -> Mapping[str, SignalInfo]: ...

    def reference_maps(self) -> dict[str, ReferenceMap]:
        """Reference quantities the model can be compared with, by quantity name."""
        return {}


# ------------------------------------------------------------- model contract
# What a solver may know about a model.  A solver names no coordinate, body,
# sensor or muscle: it asks the model's Layout for the role of each one (the
# floating base, the per-side joints), the mirror map for symmetry, and calls
# the model's CasADi Functions and forward view by name.  docs/models.md walks
# through implementing it, with gait2d as the worked example.


@dataclass(frozen=True)
class Variable:
    """One named channel of the state/control layout.

    ``lower <= value <= upper`` in ``unit`` (SI: m, rad, N, 1) is the
    model's admissible range (joint limits; a solver may tighten it, never
    widen it); ``scale`` is the typical magnitude (same unit, > 0) by which
    solvers divide the variable so that every scaled variable is O(1).
    """

    name: str
    unit: str
    lower: float
    upper: float
    scale: float = 1.0


@dataclass(frozen=True)
class FloatingBase:
    """The coordinates of the root body (planar gait: three of them).

    * ``forward`` (m): translation along the direction of travel; a periodic
      gait advances it by the distance travelled, every other coordinate is
      periodic (up to the mirror map).
    * ``vertical`` (m): height of the root body's origin above the ground.
    * ``orientation`` (rad): pitch of the root body, positive = posterior
      tilt (leaning back).

    ``height_range`` (m) and ``orientation_range`` (rad) are model facts: the
    vertical position and orientation the root can have while the model
    walks or runs (a solver uses them as bounds).  ``root_body`` is the name
    of the root body in the forward view (its subtree centre of mass is the
    model's).
    """

    forward: str
    vertical: str
    orientation: str
    height_range: tuple[float, float]
    orientation_range: tuple[float, float]
    root_body: str


@dataclass(frozen=True)
class Side:
    """One side (leg and arm) of the model: what a gait controller needs of it.

    * ``name``: the side's label (``"r"``, ``"l"``); the first side of
      :attr:`Layout.sides` is the reference side of gait events (0 % of a
      cycle is its heel strike).
    * ``coordinates``: role -> coordinate.  Roles and their sign (all rad):
      ``hip`` (flexion positive), ``knee`` (extension positive: 0 straight,
      flexion negative), ``ankle`` (dorsiflexion positive), ``shoulder``
      (arm flexion positive), ``mtp`` (metatarsophalangeal joint, toe
      dorsiflexion positive; gait2d's toes variant); a model declares the
      roles it has.
    * ``muscles``: role -> muscle; the role is the muscle's anatomical group
      (``gluteus_maximus``, ``vasti``...), the vocabulary of reflex
      controllers (Geyer & Herr 2010).
    * ``foot``: the body whose origin is this side's ankle, in the forward view.
    * ``contact``: the name of the signal holding this foot's ground reaction
      force (N), channels ``(forward, vertical)`` labelled by
      :attr:`Layout.contact_channels`; foot contact (gait events) is its
      vertical channel above a solver's threshold.
    """

    name: str
    coordinates: Mapping[str, str]
    muscles: Mapping[str, str]
    foot: str
    contact: str


@dataclass(frozen=True)
class Layout:
    """The state/control layout of a musculoskeletal model, by name.

    State ``x = (q, qdot, a, a_torque, s)`` and controls ``u = (qddot, e,
    e_torque, sdot)``: ``q``, ``qdot``, ``qddot`` and every joint-torque vector in
    the order of ``coordinates`` (units rad|m and per second); ``a``, ``e``
    (1, in [0, 1]) in the order of ``muscles``; ``a_torque``, ``e_torque``
    (1, in [-1, 1]) in the order of ``torque_actuators``.  ``s``: the model's
    extra muscle states, ``muscle_states`` (names, units, bounds, scales;
    e.g. gait2d's compliant tendons: the normalised tendon forces F~T, 1),
    ``sdot`` their time derivatives, ``muscle_state_rates`` (the controls of
    implicit collocation, in the same order), and ``muscle_residuals`` names
    the implicit equations (dimensionless, O(1), ``== 0``: the CasADi view's
    ``muscle_state_residual``) that tie ``sdot`` to the state; a model without
    such states (rigid tendons) declares none, and every ``s``/``sdot``
    input or output then has size 0.  ``actuated`` maps
    each torque actuator to the coordinate it drives; ``joints`` maps the
    unsided roles (``lumbar``: trunk extension, rad, positive backwards) to
    coordinates.  ``postures`` holds named reference postures (coordinate ->
    value; ``mid_stride``: the first side's leg forward), unlisted coordinates 0.
    ``body_mass`` (kg) and ``gravity`` (m/s^2, > 0) give :attr:`weight` (N).
    Invariants (checked by :meth:`check`): names unique, every role, base and
    actuated coordinate in ``coordinates``, ``lower < upper``, ``scale > 0``.
    """

    coordinates: tuple[Variable, ...]
    muscles: tuple[str, ...]
    torque_actuators: tuple[str, ...]
    actuated: Mapping[str, str]
    base: FloatingBase
    sides: tuple[Side, ...]
    joints: Mapping[str, str]
    body_mass: float
    gravity: float
    contact_channels: tuple[str, str] = ("Fx", "Fy")
    postures: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    muscle_states: tuple[Variable, ...] = ()
    muscle_state_rates: tuple[Variable, ...] = ()
    muscle_residuals: tuple[str, ...] = ()

    @property
    def coordinate_names(self) -> list[str]:
        return [c.name for c in self.coordinates]

    @property
    def nq(self) -> int:
        return len(self.coordinates)

    @property
    def nm(self) -> int:
        return len(self.muscles)

    @property
    def na(self) -> int:
        return len(self.torque_actuators)

    @property
    def ns(self) -> int:
        """Number of extra muscle states ``s`` (0 without any)."""
        return len(self.muscle_states)

    @property
    def nr(self) -> int:
        """Number of implicit muscle-state residuals."""
        return len(self.muscle_residuals)

    def muscle_state_bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(s_lower, s_upper, s_scale, sdot_lower, sdot_upper, sdot_scale)`` as arrays (length ns each)."""
        def arr(vs: tuple[Variable, ...], attr: str) -> np.ndarray:
            return np.array([getattr(v, attr) for v in vs], dtype=float)

        S, D = self.muscle_states, self.muscle_state_rates
        return (arr(S, "lower"), arr(S, "upper"), arr(S, "scale"), arr(D, "lower"), arr(D, "upper"),
                arr(D, "scale"))

    @property
    def weight(self) -> float:
        """Body weight (N): ``body_mass * gravity``."""
        return float(self.body_mass) * float(self.gravity)

    def index(self, coordinate: str) -> int:
        """Position of ``coordinate`` in ``q``."""
        return self.coordinate_names.index(coordinate)

    def side_coordinate(self, side: int, role: str) -> str:
        """The coordinate of ``role`` on side ``side`` (0: the reference side)."""
        return self.sides[side].coordinates[role]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` of ``q`` as arrays."""
        return (np.array([c.lower for c in self.coordinates]), np.array([c.upper for c in self.coordinates]))

    def scales(self) -> np.ndarray:
        return np.array([c.scale for c in self.coordinates])

    def posture(self, name: str) -> np.ndarray:
        """The named posture as a ``q`` vector (unlisted coordinates 0)."""
        if name not in self.postures:
            raise InputError(f"the model has no posture {name!r}; it has {sorted(self.postures)}")
        q = np.zeros(self.nq)
        for c, v in self.postures[name].items():
            q[self.index(c)] = float(v)
        return q

    def check(self) -> None:
        """Raise :class:`ValueError` when an invariant of the layout does not hold."""
        names = self.coordinate_names
        for what, seq in (("coordinate", names), ("muscle", self.muscles),
                          ("torque actuator", self.torque_actuators)):
            if len(set(seq)) != len(seq):
                raise ValueError(f"layout: duplicate {what} names")
        refs = [self.base.forward, self.base.vertical, self.base.orientation, *self.joints.values(),
                *self.actuated.values()]
        refs += [c for s in self.sides for c in s.coordinates.values()]
        for p in self.postures.values():
            refs += list(p)
        bad = sorted(set(refs) - set(names))
        if bad:
            raise ValueError(f"layout: unknown coordinates {bad}")
        bad = sorted({m for s in self.sides for m in s.muscles.values()} - set(self.muscles))
        if bad:
            raise ValueError(f"layout: unknown muscles {bad}")
        if set(self.actuated) != set(self.torque_actuators):
            raise ValueError("layout: 'actuated' must map every torque actuator")
        for c in self.coordinates:
            if not (c.lower < c.upper and c.scale > 0):
                raise ValueError(f"layout: coordinate {c.name!r} needs lower < upper and scale > 0")
        if not (self.body_mass > 0 and self.gravity > 0):
            raise ValueError("layout: body_mass and gravity must be > 0")
        if len(self.muscle_state_rates) != len(self.muscle_states):
            raise ValueError("layout: one muscle_state_rates entry per muscle state")
        for what, seq in (("muscle state", [v.name for v in self.muscle_states]),
                          ("muscle state rate", [v.name for v in self.muscle_state_rates]),
                          ("muscle residual", list(self.muscle_residuals))):
            if len(set(seq)) != len(seq):
                raise ValueError(f"layout: duplicate {what} names")
        for v in (*self.muscle_states, *self.muscle_state_rates):
            if not (v.lower < v.upper and v.scale > 0):
                raise ValueError(f"layout: muscle state {v.name!r} needs lower < upper and scale > 0")


@runtime_checkable
class MirrorMap(Protocol):
    """Left/right mirror of states, controls and signals.

    ``apply(signal, x)`` mirrors the channels (axis 0) of a value of the
    named signal (NumPy or CasADi); ``matrix(signal)`` is the signed
    permutation ``P`` with ``mirror(x) = P @ x``, an involution (``P @ P =
    I``); ``perm_sign(signal)`` its ``(perm, sign)`` with ``mirror(x)[i] =
    sign[i] * x[perm[i]]`` (``KeyError`` for a signal without channel
    mirror, e.g. a per-foot signal); ``swap_name`` maps a per-side signal
    name to the other side's (``grf_r`` <-> ``grf_l``), others to themselves.
    ``matrix("q")``, ``matrix("a")``, ``matrix("a_torque")``, ``matrix("s")``
    and ``matrix("sdot")`` (the extra muscle states and their rates; 0 x 0
    for a model without them) exist for every model.
    """

    def apply(self, signal: str, x: Any) -> Any: ...

    def matrix(self, signal: str) -> np.ndarray: ...

    def perm_sign(self, signal: str) -> tuple[np.ndarray, np.ndarray]: ...

    def swap_name(self, signal: str) -> str: ...


#: The CasADi Functions every model with the ``casadi`` capability provides,
#: with their named inputs and outputs (a model may add outputs and
#: Functions).  ``ns``: contact points.  Solvers call them by name only:
#: ``view.functions["contact"](q=q, qdot=qdot)["depth"]``.
#:
#: * ``kinematics``: ``q`` -> ``com`` (m, whole-body centre of mass [forward,
#:   vertical]), ``clearance`` (m, ns: height of each contact surface above the
#:   ground, negative when penetrating).
#: * ``contact``: ``q, qdot`` -> ``tau_contact`` (generalized contact forces),
#:   ``depth`` (m, ns, penetration), and one output per side named as the
#:   side's ``contact`` signal (N, 2: forward, vertical).
#: * ``joint_torques``: ``q, qdot, a, a_torque, s`` -> ``tau`` (net joint torques).
#: * ``mass_matrix``: ``q`` -> ``M``;  ``bias_forces``: ``q, qdot`` -> ``bias``
#:   (``M qddot + bias`` are the inverse dynamics without contact).
#: * ``dynamics_residual``: ``q, qdot, qddot, a, a_torque, s`` -> ``residual``
#:   (N m|N, nq; 0 where the motion is dynamically consistent, contact included).
#: * ``activation_dynamics``: ``e, a`` -> ``adot`` (1/s);
#:   ``torque_activation_dynamics``: ``e_torque, a_torque`` -> ``a_torque_dot``.
#: * ``muscle_forces``: ``q, qdot, a, s, sdot`` -> ``F`` (N), ``lMtilde`` (1).
#: * the extra muscle states ``s`` (:attr:`Layout.muscle_states`; size 0 when
#:   the model has none): ``muscle_state_residual``: ``q, qdot, a, s, sdot`` ->
#:   ``residual`` (nr, the implicit equations, 0 when they hold: collocation);
#:   ``muscle_state_dynamics``: ``q, qdot, a, s`` -> ``sdot`` (the explicit
#:   form, the residual solved for ``sdot``); ``muscle_state_step``: ``q, qdot,
#:   a, s, dt`` -> ``sdot`` (the rate of one forward-simulation step of ``dt``
#:   s, ``s + dt sdot``: the model's stable integrator of the explicit form);
#:   ``muscle_state_initial``: ``q, qdot, a`` -> ``s`` (a consistent initial
#:   state: guesses, simulation starts).
#: * ``signals``: ``q, qdot, qddot, a, e, a_torque, e_torque, s, sdot`` -> every
#:   signal of ``model.signals()``, by name.
CASADI_FUNCTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "kinematics": (("q",), ("com", "clearance")),
    "contact": (("q", "qdot"), ("tau_contact", "depth")),
    "joint_torques": (("q", "qdot", "a", "a_torque", "s"), ("tau",)),
    "mass_matrix": (("q",), ("M",)),
    "bias_forces": (("q", "qdot"), ("bias",)),
    "dynamics_residual": (("q", "qdot", "qddot", "a", "a_torque", "s"), ("residual",)),
    "activation_dynamics": (("e", "a"), ("adot",)),
    "torque_activation_dynamics": (("e_torque", "a_torque"), ("a_torque_dot",)),
    "muscle_forces": (("q", "qdot", "a", "s", "sdot"), ("F", "lMtilde")),
    "muscle_state_residual": (("q", "qdot", "a", "s", "sdot"), ("residual",)),
    "muscle_state_dynamics": (("q", "qdot", "a", "s"), ("sdot",)),
    "muscle_state_step": (("q", "qdot", "a", "s", "dt"), ("sdot",)),
    "muscle_state_initial": (("q", "qdot", "a"), ("s",)),
    "signals": (("q", "qdot", "qddot", "a", "e", "a_torque", "e_torque", "s", "sdot"), ()),
}


@runtime_checkable
class CasadiView(Protocol):
    """A model's equations as ``casadi.Function`` objects with named inputs and outputs.

    ``functions`` maps the names of :data:`CASADI_FUNCTIONS` (at least) to
    Functions that evaluate on numbers and on SX/MX symbols alike;
    ``signal_names`` lists the outputs of ``functions["signals"]`` in order.
    """

    functions: Mapping[str, Any]
    signal_names: Sequence[str]


def check_casadi_view(view: Any, layout: Layout) -> None:
    """Raise :class:`ValueError` when ``view`` lacks a Function, input or output of the contract."""
    fns = getattr(view, "functions", None)
    if not isinstance(fns, Mapping):
        raise TypeError("casadi view: no 'functions' mapping")
    need = {k: (i, o) for k, (i, o) in CASADI_FUNCTIONS.items()}
    need["contact"] = (need["contact"][0], need["contact"][1] + tuple(s.contact for s in layout.sides))
    for name, (ins, outs) in need.items():
        f = fns.get(name)
        if f is None:
            raise ValueError(f"casadi view: missing Function {name!r}")
        if tuple(f.name_in()) != ins:
            raise ValueError(f"casadi view: {name!r} inputs are {f.name_in()}, expected {list(ins)}")
        missing = sorted(set(outs) - set(f.name_out()))
        if missing:
            raise ValueError(f"casadi view: {name!r} lacks outputs {missing}")
    sizes = {"q": layout.nq, "qdot": layout.nq, "qddot": layout.nq, "a": layout.nm, "e": layout.nm,
             "a_torque": layout.na, "e_torque": layout.na, "s": layout.ns, "sdot": layout.ns, "dt": 1}
    for name in ("signals", "muscle_state_residual", "muscle_state_step"):
        f = fns[name]
        for i, n in enumerate(f.name_in()):
            if f.size_in(i) != (sizes[n], 1) and not (sizes[n] == 0 and f.numel_in(i) == 0):
                raise ValueError(f"casadi view: input {n!r} of {name!r} has size {f.size_in(i)}, "
                                 f"expected {sizes[n]}")
    outs = {"muscle_state_residual": ("residual", layout.nr), "muscle_state_dynamics": ("sdot", layout.ns),
            "muscle_state_step": ("sdot", layout.ns), "muscle_state_initial": ("s", layout.ns)}
    for name, (out, n) in outs.items():
        if fns[name].numel_out(fns[name].index_out(out)) != n:
            raise ValueError(f"casadi view: output {out!r} of {name!r} must have {n} entries")
    f = fns["signals"]
    if list(f.name_out()) != list(view.signal_names):
        raise ValueError("casadi view: 'signal_names' differs from the outputs of 'signals'")


#: The compiled functions of a forward step (:class:`ForwardStep`), each with
#: its named inputs and outputs (layout order, SI units):
#:
#: * ``forces``: ``q, qdot, a, s`` -> ``tau_applied`` (N m|N, nq: muscle plus
#:   passive joint torques, equal to the CasADi view's ``joint_torques``
#:   ``tau`` at ``a_torque = 0``), ``F`` (N, nm: equal to ``muscle_forces``
#:   ``F``), ``lMtilde`` (1, nm: normalised fibre lengths, ``muscle_forces``);
#: * ``activation``: ``e, a`` -> ``adot`` (1/s, nm: ``activation_dynamics``);
#: * ``muscle_state``: ``q, qdot, a, s, dt`` -> ``sdot`` (ns: the model's
#:   ``muscle_state_step``; the simulation sets ``s <- s + dt sdot``; size 0
#:   for a model without extra muscle states).
FORWARD_STEP_FUNCTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "forces": (("q", "qdot", "a", "s"), ("tau_applied", "F", "lMtilde")),
    "activation": (("e", "a"), ("adot",)),
    "muscle_state": (("q", "qdot", "a", "s", "dt"), ("sdot",)),
}


@runtime_checkable
class CompiledStepFunction(Protocol):
    """One compiled function of a :class:`ForwardStep` (:class:`paretogait.codegen.CompiledFunction`).

    Flat calling convention ``void f(const double* in, double* out)`` at
    ``address`` (what a compiled loop calls); ``inputs`` / ``outputs`` map
    each name to ``(offset, (rows, cols))`` in the flat arrays of ``n_in`` /
    ``n_out`` doubles; calling it with named inputs returns the outputs by name.
    """

    address: int
    inputs: Mapping[str, tuple[int, tuple[int, int]]]
    outputs: Mapping[str, tuple[int, tuple[int, int]]]
    n_in: int
    n_out: int

    def __call__(self, **inputs: Any) -> dict[str, np.ndarray]: ...


@runtime_checkable
class ForwardStep(Protocol):
    """The model's own forces and muscle state derivative for forward simulation, compiled.

    Slots named as :data:`FORWARD_STEP_FUNCTIONS`: ``forces``,
    ``activation`` and ``muscle_state`` (:class:`CompiledStepFunction`).  They must come from the
    same definition as the CasADi view (not a second copy of the physics)
    and equal it to 1e-9 (checked by the conformance suite).
    """

    forces: CompiledStepFunction
    activation: CompiledStepFunction
    muscle_state: CompiledStepFunction


def check_forward_step(step: Any) -> None:
    """Raise :class:`ValueError` when ``step`` lacks a slot, input or output of :data:`FORWARD_STEP_FUNCTIONS`."""
    for slot, (ins, outs) in FORWARD_STEP_FUNCTIONS.items():
        f = getattr(step, slot, None)
        if f is None:
            raise ValueError(f"forward step: missing slot {slot!r}")
        missing = sorted((set(ins) - set(f.inputs)) | (set(outs) - set(f.outputs)))
        if missing:
            raise ValueError(f"forward step: {slot!r} lacks inputs/outputs {missing}")


@runtime_checkable
class ForwardView(Protocol):
    """A model for forward simulation: a MuJoCo model plus a compiled step of the model's own forces.

    * ``model``: the ``mujoco.MjModel``; its time step is the simulation's.
    * ``qpos_address`` / ``qvel_address``: int arrays (length nq), where each
      coordinate of the layout sits in ``qpos`` / ``qvel`` (-1 when the view
      welds the coordinate).
    * ``foot_bodies``: MuJoCo body ids of each side's foot (layout order);
      ``root_body``: the root body id (its ``subtree_com`` is the model's COM).
    * ``contact_sensors``: ``sensordata`` address of each side's net foot
      contact force (3 values, world frame, the force the foot exerts; the
      GRF is minus it); ``contact_geom_side``: int array over geoms, the side
      index of each contact geom, -1 for the others.
    * ``forward_step()``: the compiled step of the model's own forces, a
      :class:`ForwardStep` (``forces(q, qdot, a, s) -> tau_applied, F,
      lMtilde``; ``activation(e, a) -> adot``; ``muscle_state(q, qdot, a, s,
      dt) -> sdot``), the same object for every view of one model; the
      simulation loop applies ``tau_applied`` through ``qfrc_applied``,
      advances ``a`` with ``adot`` (explicit Euler at the MuJoCo time step)
      and then ``s`` by ``dt sdot`` (``muscle_state`` at the posture and
      activations the step ends in, the states ``s`` it starts from).
    * ``simulator()``: a stepper with ``reset(q, qdot, a, a_torque, s)``,
      ``step(e, e_torque)``, ``data``, ``a`` (activations) and ``s`` (extra
      muscle states).
    * ``q_to_qpos``, ``qpos_to_q``, ``qdot_to_qvel``, ``qvel_to_qdot``: maps
      between the layout's order and MuJoCo's.
    """

    model: Any
    qpos_address: np.ndarray
    qvel_address: np.ndarray
    foot_bodies: np.ndarray
    root_body: int
    contact_sensors: np.ndarray
    contact_geom_side: np.ndarray

    def forward_step(self) -> ForwardStep: ...

    def simulator(self) -> Any: ...

    def q_to_qpos(self, q: np.ndarray) -> np.ndarray: ...

    def qpos_to_q(self, qpos: np.ndarray) -> np.ndarray: ...

    def qdot_to_qvel(self, qdot: np.ndarray) -> np.ndarray: ...

    def qvel_to_qdot(self, qvel: np.ndarray) -> np.ndarray: ...


class GaitModel(Model):
    """A musculoskeletal gait model: the contract the collocation and reflex solvers use.

    Implement ``_layout()`` (a :class:`Layout`, cached by :meth:`layout`),
    ``mirror`` (a :class:`MirrorMap`), ``casadi_view()`` (a
    :class:`CasadiView`, capability ``"casadi"``) and, for forward
    simulation, ``forward_view(timestep=None)`` (a :class:`ForwardView`,
    capability ``"mujoco"``; another ``timestep`` (s) returns a private view,
    the cached one is never modified) whose ``forward_step()`` (a
    :class:`ForwardStep`, also :meth:`forward_step`) is the model's compiled
    force step.  Besides the layout's signals, the
    model's ``signals()`` must provide ``q``, ``qdot``, ``a``, ``e``,
    ``a_torque``, ``e_torque``, ``F_muscle``, ``lMtilde``, ``tau``, ``com``
    and each side's contact signal.
    """

    def layout(self) -> Layout:
        """The :class:`Layout` (built once, cached)."""
        if getattr(self, "layout_", None) is None:
            lay = self._layout()
            lay.check()
            self.layout_ = lay
        return self.layout_

    @abstractmethod
    def _layout(self) -> Layout: ...

    @property
    @abstractmethod
    def mirror(self) -> MirrorMap: ...

    @abstractmethod
    def casadi_view(self) -> CasadiView: ...

    @abstractmethod
    def max_muscle_forces(self) -> np.ndarray:
        """Maximal isometric force (N, > 0) of each muscle, in the layout's order."""

    def forward_view(self, *, timestep: float | None = None) -> ForwardView:
        raise NotImplementedError(f"model {self.plugin_name!r} has no forward view")

    def forward_step(self) -> ForwardStep:
        """The compiled forward step of the model's own forces (:class:`ForwardStep`), that of its forward view."""
        return self.forward_view().forward_step()

    @property
    def weight(self) -> float:
        """Body weight (N)."""
        return self.layout().weight


# ----------------------------------------------------------------- objectives
class Objective(Plugin):
    """One criterion of the lower level, written once over named model signals.

    ``kind = "integral"``: ``J = (1/d) * integral of integrand dt`` over the
    simulated (half) cycle, ``d`` the distance travelled when
    ``per_distance`` is true (seed 000, equation 1).  ``kind = "terminal"``:
    ``J = integrand`` at the last node (used by analytic test problems).

    ``_integrand`` receives, for one node, a mapping from signal name to a
    CasADi column (``SX``/``MX``) of that signal's size and returns a scalar
    expression.  The same definition is used symbolically inside collocation
    and numerically on a recorded trajectory (``evaluate``), through a CasADi
    ``Function`` mapped over the nodes.  ``_integrand`` must not mutate the
    mapping.
    """

    family = "objectives"
    kind: ClassVar[Literal["integral", "terminal"]] = "integral"
    #: Signals the integrand reads; override ``required_signals`` when they
    #: depend on parameters.
    signals: ClassVar[tuple[str, ...]] = ()
    per_distance: ClassVar[bool] = True
    unit: ClassVar[str] = ""

    def required_signals(self) -> tuple[str, ...]:
        return tuple(self.signals)

    def check_model(self, model: Model) -> None:
        """Raise :class:`InputError` when ``model`` lacks a signal this objective needs."""
        available = model.signals()
        for name in self.required_signals():
            if name not in available:
                raise InputError(
                    f"objective {self.plugin_name!r} needs signal {name!r}, which model "
                    f"{model.plugin_name!r} does not provide; it provides: "
                    f"{', '.join(sorted(available)) or '(none)'}"
                )

    def integrand(self, s: Mapping[str, Any]) -> Any:
        """The scalar integrand (or terminal value) for one node's signals ``s``."""
        missing = [n for n in self.required_signals() if n not in s]
        if missing:
            raise InputError(f"objective {self.plugin_name!r}: missing signals {missing}")
        out = self._integrand(s)
        shape = getattr(out, "shape", ())
        if shape not in ((), (1, 1), (1,)):
            raise TypeError(
                f"objective {self.plugin_name!r}: _integrand must return a scalar, got shape {shape}"
            )
        return out

    @abstractmethod
    def _integrand(self, s: Mapping[str, Any]) -> Any: ...

    def evaluate(self, trajectory: Trajectory) -> float:
        """Value of the objective on a recorded trajectory (a number)."""
        import casadi as ca

        names = self.required_signals()
        for n in names:
            if n not in trajectory.signals:
                raise InputError(
                    f"objective {self.plugin_name!r} needs signal {n!r}, not in the trajectory "
                    f"(it has: {', '.join(sorted(trajectory.signals))})"
                )
        data = [np.atleast_2d(np.asarray(trajectory.signals[n], dtype=float)) for n in names]
        n_nodes = data[0].shape[1] if data else 1
        # The integrand Function and its map are cached per signal sizes and node count
        # (an objective evaluated on many trajectories, as in a CMA-ES loop, builds them once).
        key = (tuple(names), tuple(d.shape[0] for d in data))
        cache = self.__dict__.setdefault("evaluate_cache_", {})
        f = cache.get(key)
        if f is None:
            syms = {n: ca.SX.sym(n, d.shape[0]) for n, d in zip(names, data)}
            f = cache[key] = ca.Function("integrand", [syms[n] for n in names], [self.integrand(syms)])
        if self.kind == "terminal":
            return float(f(*[d[:, -1] for d in data]))
        fm = cache.get((key, n_nodes))
        if fm is None:
            if len(cache) > 16:
                cache.clear()
                cache[key] = f
            fm = cache[(key, n_nodes)] = f.map(n_nodes)
        values = np.asarray(fm(*data)).ravel()
        t = np.asarray(trajectory.time, dtype=float)
        total = float(np.trapezoid(values, t))
        if self.per_distance:
            if not trajectory.distance > 0:
                raise InputError(
                    f"objective {self.plugin_name!r}: distance travelled must be > 0, "
                    f"got {trajectory.distance}"
                )
            total /= trajectory.distance
        return total


# ------------------------------------------------------------- scalarisation
class Scalarization(Plugin):
    """Combines normalised objective values ``Jn`` (length ``n_obj``) with weights ``w``.

    ``formulate(Jn, w, t)`` returns ``(objective, constraints)`` where every
    constraint expression must be ``<= 0``; ``t`` is the epigraph variable
    (a scalar symbol) that solvers create when ``uses_epigraph`` is true, and
    ``None`` otherwise.  It works on numbers and CasADi expressions alike.
    ``value(Jn, w)`` is the scalarised value of a known objective vector.
    """

    family = "scalarizations"
    uses_epigraph: ClassVar[bool] = False

    def formulate(self, Jn: Sequence[Any], w: Any, t: Any = None) -> tuple[Any, list[Any]]:
        """``w`` is a 1-D array of numbers or a CasADi column of parameters."""
        n_w = int(w.shape[0]) if hasattr(w, "shape") else len(w)
        if len(Jn) != n_w:
            raise InputError(f"{n_w} weights for {len(Jn)} objectives")
        if self.uses_epigraph and t is None:
            raise TypeError(f"scalarization {self.plugin_name!r} needs an epigraph variable t")
        return self._formulate(list(Jn), [w[i] for i in range(n_w)], t)

    @abstractmethod
    def _formulate(self, Jn: list[Any], w: list[Any], t: Any) -> tuple[Any, list[Any]]: ...

    def value(self, Jn: Sequence[float], w: np.ndarray) -> float:
        """Scalarised value of a known normalised objective vector."""
        Jn = [float(v) for v in Jn]
        if self.uses_epigraph:
            # the smallest t that satisfies every constraint
            t = max(float(wi) * ji for wi, ji in zip(w, Jn))
            obj, _ = self.formulate(Jn, np.asarray(w, dtype=float), t)
            return float(obj)
        obj, _ = self.formulate(Jn, np.asarray(w, dtype=float), None)
        return float(obj)


# -------------------------------------------------------------- normalisation
@dataclass(frozen=True)
class Normalization:
    """``Jn = (J - utopia) / (nadir - utopia)``, per objective.

    A span of zero (degenerate anchors) is replaced by 1 so that nothing is
    divided by zero; the stored utopia and nadir stay as computed.
    """

    utopia: np.ndarray
    nadir: np.ndarray

    @staticmethod
    def identity(n_obj: int) -> Normalization:
        return Normalization(np.zeros(n_obj), np.ones(n_obj))

    @property
    def span(self) -> np.ndarray:
        span = np.asarray(self.nadir, dtype=float) - np.asarray(self.utopia, dtype=float)
        return np.where(np.abs(span) > 1e-12, span, 1.0)

    def apply(self, J: Sequence[Any]) -> list[Any]:
        return [(j - u) / s for j, u, s in zip(J, self.utopia, self.span)]


def check_weights(w: Any, n_obj: int, *, what: str = "weights") -> np.ndarray:
    """Validate a weight vector on the simplex and return it as a float array."""
    try:
        arr = np.asarray(w, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a list of numbers; got {w!r}") from None
    if arr.size != n_obj:
        raise InputError(f"{what} must have {n_obj} entries (one per objective); got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{what} must be finite; got {arr.tolist()}")
    if np.any(arr < 0):
        raise InputError(f"{what} must be >= 0; got {arr.tolist()}")
    if not math.isclose(float(arr.sum()), 1.0, abs_tol=1e-6):
        raise InputError(f"{what} must sum to 1; got {arr.tolist()} (sum {arr.sum():.6g})")
    return arr


@dataclass
class Problem:
    """Everything a lower-level solver needs besides the weights.

    ``token`` identifies the problem (a hash of the study's lower-level
    configuration) so that worker processes can cache what they build from it.
    ``reference`` is the study's reference data (or ``None``), for solvers that
    build data-informed initial guesses from it.
    """

    model: Model
    objectives: list[Objective]
    scalarization: Scalarization
    normalization: Normalization
    token: str = ""
    settings: dict[str, Any] = field(default_factory=dict)
    reference: Any = None

    @property
    def n_obj(self) -> int:
        return len(self.objectives)

    def objective_names(self) -> list[str]:
        """Unique display names of the objectives (``name`` or ``name#k`` on repeats)."""
        names: list[str] = []
        for obj in self.objectives:
            base = obj.plugin_name or type(obj).__name__
            k, name = 1, base
            while name in names:
                k += 1
                name = f"{base}#{k}"
            names.append(name)
        return names


# -------------------------------------------------------------------- solvers
class Solver(Plugin):
    """A lower-level solver: weights -> predicted gait (a :class:`SolveResult`).

    ``solve`` validates ``w`` (length, >= 0, sums to 1) and the model's
    capabilities, calls ``_solve``, times it and turns any exception raised by
    ``_solve`` into a ``FAIL`` result carrying the message: a failed solve is
    data and never crashes a study.  A result claiming ``COMPLETE`` with a
    non-finite objective vector is turned into ``FAIL``.

    ``warm_start`` is a previous result of the same problem (the runner passes
    the one with the nearest weights), or ``None``.  ``_solve`` must not
    mutate it.  ``seed`` makes stochastic solvers reproducible.
    """

    family = "solvers"
    #: Model capabilities this solver needs (checked when a study is built).
    requires: ClassVar[frozenset[str]] = frozenset()

    def check_model(self, model: Model) -> None:
        missing = set(self.requires) - set(model.capabilities)
        if missing:
            raise InputError(
                f"solver {self.plugin_name!r} needs a model with {sorted(missing)}; model "
                f"{model.plugin_name!r} offers {sorted(model.capabilities) or 'nothing'}"
            )

    def solve(
        self,
        problem: Problem,
        w: Any,
        *,
        warm_start: SolveResult | None = None,
        seed: int = 0,
        normalize: bool = True,
    ) -> SolveResult:
        import time

        w = check_weights(w, problem.n_obj)
        self.check_model(problem.model)
        start = time.perf_counter()
        try:
            result = self._solve(problem, w, warm_start=warm_start, seed=seed, normalize=normalize)
        except InputError:
            raise
        except Exception as exc:  # noqa: BLE001 - a failed solve is data
            result = SolveResult.failed(f"{type(exc).__name__}: {exc}", status="exception")
        result.wall_time = time.perf_counter() - start
        if result.state == "COMPLETE":
            F = np.asarray(result.F, dtype=float)
            if F.shape != (problem.n_obj,) or not np.all(np.isfinite(F)):
                result = SolveResult.failed(
                    f"solver returned a non-finite or mis-shaped objective vector {F.tolist()}",
                    status="invalid_F",
                    wall_time=result.wall_time,
                )
            else:
                result.F_norm = np.asarray(problem.normalization.apply(F), dtype=float)
        return result

    @abstractmethod
    def _solve(
        self,
        problem: Problem,
        w: np.ndarray,
        *,
        warm_start: SolveResult | None,
        seed: int,
        normalize: bool,
    ) -> SolveResult: ...


# ------------------------------------------------------------------- searches
class Search(Plugin):
    """An upper-level search over weight vectors, ask/tell.

    Call order: ``start(n_obj, seed, fit_labels=...)`` once; then repeatedly
    ``ask()`` and ``tell(W, fitness, failed=...)``, exactly one ``tell`` per
    non-empty ``ask``, with the rows of ``W`` in the order asked.  ``ask``
    returns an array of shape ``(n, n_obj)`` of weight vectors on the simplex;
    an empty array means the search is finished (``stop_reason_`` then says
    why: ``"budget"``, ``"mesh_size"``...).  ``fitness`` has shape
    ``(n, n_fit)``: the deviations of the predictions (a failed evaluation
    carries the study's penalty value, never NaN, and is flagged in
    ``failed``).  ``n_fit`` is 1 for a search that minimises the summed
    deviation (``n_fit = 1``, seed 000 equation 4) and the number of
    ``fit_labels`` (the ``[[reference.metrics]]`` labels, or the objective
    names without a reference) for a search that takes them as separate
    objectives (``n_fit = "any"``).  A search must be deterministic given
    ``seed`` and the told values: the runner resumes a study by replaying it.

    A search may say how many evaluations it will ask at most
    (``budget_``); the conformance suite checks it never asks more.
    """

    family = "searches"
    #: True when the search needs a fitness (a reference) to proceed.
    needs_fitness: ClassVar[bool] = False
    #: How many fitness values per evaluation the search uses (1 or "any").
    n_fit: ClassVar[int | str] = 1
    #: The fewest fitness columns a search with ``n_fit = "any"`` works with.
    min_fit: ClassVar[int] = 1

    def start(self, n_obj: int, seed: int, *, fit_labels: Sequence[str] = ()) -> None:
        if n_obj < 1:
            raise InputError(f"a search needs at least one objective; got {n_obj}")
        labels = [str(x) for x in fit_labels]
        if self.n_fit == 1:
            n_fit = 1
        else:
            n_fit = len(labels)
            if n_fit < self.min_fit:
                raise InputError(
                    f"search {self.plugin_name or type(self).__name__!r} takes every deviation "
                    f"term as an objective and needs at least {self.min_fit}; got {n_fit} "
                    f"({', '.join(labels) or 'none'}): list more [[reference.metrics]]"
                )
        self.n_obj_ = int(n_obj)
        self.seed_ = int(seed)
        self.n_told_ = 0
        self.n_fit_ = n_fit
        self.fit_labels_ = labels
        self.stop_reason_ = ""
        self.pending_: np.ndarray | None = None
        self._start(self.n_obj_, self.seed_)

    def _start(self, n_obj: int, seed: int) -> None:
        """Initialise the search state (optional)."""

    def ask(self) -> np.ndarray:
        if not hasattr(self, "n_obj_"):
            raise RuntimeError("Search.start must be called before ask")
        if self.pending_ is not None:
            raise RuntimeError("tell must be called once per ask before the next ask")
        W = np.atleast_2d(np.asarray(self._ask(), dtype=float))
        if W.size == 0:
            if not self.stop_reason_:
                self.stop_reason_ = "finished"
            return np.zeros((0, self.n_obj_))
        for row in W:
            check_weights(row, self.n_obj_, what=f"weights asked by search {self.plugin_name!r}")
        self.pending_ = W
        return W

    @abstractmethod
    def _ask(self) -> np.ndarray: ...

    def tell(self, W: np.ndarray, fitness: np.ndarray, *, failed: Any = None) -> None:
        """``failed[k]`` is true when evaluation ``k`` failed (its fitness is the penalty)."""
        if self.pending_ is None:
            raise RuntimeError("tell called without a pending ask")
        W = np.atleast_2d(np.asarray(W, dtype=float))
        if W.shape != self.pending_.shape or not np.allclose(W, self.pending_):
            raise RuntimeError("tell must receive the weights of the last ask, in order")
        fitness = np.asarray(fitness, dtype=float).reshape(len(W), -1)
        if np.any(np.isnan(fitness)):
            raise InputError("fitness contains NaN; failed evaluations must carry the penalty value")
        if fitness.shape[1] != self.n_fit_:
            raise InputError(
                f"search {self.plugin_name!r} expects {self.n_fit_} fitness value(s) per "
                f"evaluation; got {fitness.shape[1]}"
            )
        failed_mask = (np.zeros(len(W), dtype=bool) if failed is None
                       else np.asarray(failed, dtype=bool).reshape(len(W)))
        self.pending_ = None
        self.n_told_ += len(W)
        self._tell(W, fitness, failed_mask)

    def _tell(self, W: np.ndarray, fitness: np.ndarray,
              failed: np.ndarray) -> None:
        """Update the search state with the fitness of the asked weights (optional)."""


# -------------------------------------------------------------------- metrics
class Metric(Plugin):
    """A deviation between a predicted gait and reference data (lower is better).

    ``evaluate(trajectory, reference)`` returns a finite float >= 0.  The
    trajectory's ``cycle`` signals (on its ``percent`` grid) are compared with
    the reference quantities through the model's :class:`ReferenceMap`.
    """

    family = "metrics"

    def evaluate(self, trajectory: Trajectory, reference: Any, model: Model) -> float:
        value = float(self._evaluate(trajectory, reference, model))
        if not math.isfinite(value) or value < 0:
            raise ValueError(f"metric {self.plugin_name!r} returned {value}; must be finite and >= 0")
        return value

    @abstractmethod
    def _evaluate(self, trajectory: Trajectory, reference: Any, model: Model) -> float: ...

    def report(self, trajectory: Trajectory, reference: Any,
               model: Model) -> dict[str, dict[str, float]]:
        """Per-quantity figures behind the deviation (``{quantity: {figure: value}}``).

        Optional (``{}`` by default); ``rms_sd`` reports ``term``, ``r2``,
        ``rmse`` and ``rmse_sd``.  The runner stores them with the evaluation
        (as ``info`` figures ``dev.<label>.<quantity>.<figure>``).
        """
        return {str(q): {str(k): float(v) for k, v in figs.items()}
                for q, figs in self._report(trajectory, reference, model).items()}

    def _report(self, trajectory: Trajectory, reference: Any,
                model: Model) -> dict[str, dict[str, float]]:
        return {}

