"""The ``gait2d`` model plugin: one parameter file, a CasADi view and a MuJoCo view."""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar, Literal

from paretogait.errors import InputError
from paretogait.interfaces import (
    FloatingBase,
    GaitModel,
    Layout,
    ReferenceMap,
    Side,
    SignalInfo,
    Variable,
)

from .mirror import Mirror
from .parameters import (
    Parameters,
    coordinates_for,
    load_parameters,
    muscle_names_from,
    read_toml,
    torque_actuator_names_from,
)

__all__ = ["Gait2D", "default_parameter_file", "planar_signals"]


def default_parameter_file() -> Path:
    from paretogait.paths import models_dir

    return models_dir() / "gait2d" / "parameters.toml"


def planar_signals(q: tuple[str, ...], mus: tuple[str, ...], act: tuple[str, ...],
                   arms: tuple[str, ...] = (), states: tuple[str, ...] = ()) -> dict[str, SignalInfo]:
    """The signals of a planar model built by gait2d's views (``q`` starts with the two
    base translations); the ``*_arms`` signals only when the model has arm actuators, ``s``
    and ``sdot`` only when it has extra muscle states (``states``: compliant tendons)."""
    qu = ["m" if c in q[:2] else "rad" for c in q]
    grf = ("Fx", "Fy")
    S = SignalInfo
    out = [
        S("q", "rad|m", q, f"generalized coordinates ({', '.join(f'{c} [{u}]' for c, u in zip(q, qu))})"),
        S("qdot", "rad/s|m/s", q, "generalized velocities"),
        S("qddot", "rad/s^2|m/s^2", q, "generalized accelerations (a control in implicit collocation)"),
        S("a", "1", mus, "muscle activations in [0, 1]"),
        S("e", "1", mus, "muscle excitations in [0, 1]"),
        S("adot", "1/s", mus, "time derivative of the muscle activations"),
        S("a_torque", "1", act, "torque-actuator activations in [-1, 1] (torque = max_torque * a)"),
        S("e_torque", "1", act, "torque-actuator excitations in [-1, 1]"),
    ]
    if arms:
        out += [
            S("a_arms", "1", arms, "arm torque-actuator activations (subset of a_torque)"),
            S("e_arms", "1", arms, "arm torque-actuator excitations (subset of e_torque)"),
        ]
    out += [
        S("F_muscle", "N", mus, "musculotendon (tendon) forces"),
        S("lMtilde", "1", mus, "fibre lengths normalised by the optimal fibre length"),
        S("vM", "m/s", mus, "fibre velocities (positive = lengthening)"),
        S("vMtilde", "1", mus, "fibre velocities normalised by v_max * l_opt"),
        S("tau", "N*m|N", q, "net joint torques: muscle + passive + torque actuators (0 on the pelvis)"),
        S("tau_muscle", "N*m", q, "muscle joint torques R^T F"),
        S("tau_passive", "N*m", q, "passive joint torques (range-of-motion limits and damping)"),
        S("tau_actuator", "N*m", q, "torque-actuator joint torques"),
        S("grf_r", "N", grf, "ground reaction force on the right foot [forward, vertical]"),
        S("grf_l", "N", grf, "ground reaction force on the left foot [forward, vertical]"),
        S("edot", "W", mus, "metabolic energy rate per muscle (Bhargava et al. 2004, smooth)"),
        S("com", "m", ("x", "y"), "whole-body centre of mass"),
        S("slip_power", "W", ("total",), "power the foot-ground friction dissipates, both feet (contact.py; >= 0)"),
    ]
    if states:
        out += [
            S("s", "1", states, "normalised tendon forces F~T (compliant tendons, De Groote 2016)"),
            S("sdot", "1/s", states, "time derivative of the normalised tendon forces"),
        ]
    return {s.name: s for s in out}


def _tilt_range_problem(rng: Any) -> str | None:
    """Why ``rng`` is no pelvis-tilt range in degrees (``None``: it is one, or it is not set)."""
    if rng is None:
        return None
    try:
        vals = [float(v) for v in rng]
    except (TypeError, ValueError):
        vals = []
    if isinstance(rng, (str, bytes)) or not (
            len(vals) == 2 and all(math.isfinite(v) for v in vals) and -90.0 < vals[0] < vals[1] < 90.0):
        return f"pelvis_tilt_range must be [lower, upper] in degrees with -90 < lower < upper < 90, got {rng!r}"
    return None


class Gait2D(GaitModel):
    """Planar musculoskeletal gait model (12 DOF, 18 muscles, 3 torque actuators).

    Settings (keyword-only):

    * ``body_mass`` (kg) and ``height`` (m): the subject; segment masses scale
      with ``body_mass``, lengths with ``height``, inertias with
      ``body_mass * height**2`` and maximal isometric forces with
      ``body_mass**(2/3)`` (see ``data/models/gait2d/README.md``).
    * ``parameter_file``: a TOML file in the format of
      ``data/models/gait2d/parameters.toml``; ``None`` uses that file.
    * ``toes``: ``True`` adds a metatarsophalangeal (MTP) pin joint per foot
      (coordinates ``mtp_angle_r``/``mtp_angle_l``, appended after the default
      twelve; dorsiflexion positive) with a toe segment, a toe contact sphere
      and a passive MTP spring and damper (``[toes]`` and
      ``[coordinates.mtp_angle]`` in the parameter file; sources in the README).
      ``False`` (default) is the model as before, bit for bit.
    * ``tendons``: ``"rigid"`` (default, the model as before, bit for bit) or
      ``"compliant"``: De Groote et al. (2016) compliant tendons, the
      normalised tendon force of each muscle a muscle state (the layout's
      ``muscle_states``, named ``FTtilde_<muscle>``), its rate a collocation
      control and the Hill equilibrium an implicit residual; kT from
      ``[tendons]`` (35, triceps surae 17.5 as PredSim's gait1018; README).
    * ``contact``: the foot-ground contact: ``"default"`` (the ``[contact]``
      table: 2D_gait.osim's two spheres per foot, twice its stiffness; the
      model as before, bit for bit) or a table ``[contact_models.<name>]`` of
      the parameter file, e.g. ``"falisse2019"`` (the six spheres of Falisse
      et al. 2019, their contact law, and MuJoCo contact parameters calibrated
      to it; sources in the README, "Contact models").
    * ``foot_flat_angle`` (deg): the ankle angle (all other joints at zero)
      at which the sole is level; the contact spheres are rotated in the foot
      frame about the midpoint of the heel and ball spheres' lowest points to
      make it so.  ``None`` (default): the spheres as given, the model as
      before, bit for bit (2D_gait.osim's spheres are level at +2.4 deg; the
      OpenSim data sets' feet are flat at about -4 deg: README, "Sole").
      With ``toes = true`` the toe segment's spheres move with the sole (the
      MTP joint stays).
    * ``knee_stop`` (deg, knee flexion negative): the knees' extension
      limit, replacing the upper bound of the parameter file's knee range
      (+10 deg, 2D_gait.osim's) in both views: the collocation bound and the
      MuJoCo joint limit.  ``-5`` is the stop at 5 deg flexion of the gait2d
      manual, SCONE's H0918 model and Geyer's reflex model (README, "Knee
      stop").  ``None`` (default): the file's range, the model as before, bit
      for bit.
    * ``knee_stop_stiffness`` (N m/rad, with ``knee_stop``): the stop as a
      limit torque instead of a bound: ``-k max(q - knee_stop, 0)`` (smoothed)
      added to the knee's passive torque, the file's range left as it is, so
      that resting on the stop is a passive torque the ``passive_torque``
      objective sees.  ``114.6`` is SCONE H0918's CoordinateLimitForce
      (2 N m/deg from 5 deg flexion; README, "Knee stop").  ``None``
      (default): the stop is the range bound.
    * ``pelvis_tilt_range`` (deg, ``[lower, upper]``, positive = posterior):
      the bounds of the pelvis tilt, replacing the parameter file's
      ``[gait] pelvis_tilt_range`` (+-30 deg): the collocation bounds on the
      floating base's orientation (the forward view has no such bound).
      Falisse et al. 2019 bound every coordinate to the extremes of their
      subject's walking widened by twice their range, which for the pelvis
      tilt is ``[-3.66, 4.35]`` (README, "Gait facts").  ``None`` (default): the
      file's range, the model as before, bit for bit.
    * ``metabolic_drive``: the signal of the Bhargava et al. (2004) metabolic
      rate's activation and maintenance heat: ``"excitation"`` (default, the
      model as before, bit for bit: Bhargava's u) or ``"activation"``, as
      Falisse et al. 2019's code (3dpredictsim) and PredSim call it.  With the
      excitation, whose mean can stay below the activation it drives when it
      alternates between the nodes (activation is 4 times faster than
      deactivation), the optimum exploits that (README, "Metabolic rate").
    * ``name_prefix``: a prefix put before every coordinate, body, contact
      sphere, muscle and torque-actuator name (``""``: the parameter file's
      names).  The physics is unchanged; the contract tests use it to show
      that the solvers depend on no gait2d name.

    Views (built lazily, cached): :meth:`casadi_view` (``casadi.Function``
    objects for collocation) and :meth:`mujoco_view` (MJCF, ``MjModel`` and
    a :class:`~.mjcf_view.Simulator` for forward simulation).

    Example:

    >>> from paretogait_plugins.models.gait2d import Gait2D
    >>> model = Gait2D(body_mass=62.0, height=1.70)
    >>> model.coordinate_names()[:3]
    ['pelvis_tx', 'pelvis_ty', 'pelvis_tilt']
    >>> len(model.muscle_names())
    18
    >>> view = model.casadi_view()                       # doctest: +SKIP
    >>> view.dynamics_residual.name_in()                 # doctest: +SKIP
    ['q', 'qdot', 'qddot', 'a', 'a_torque']
    """

    capabilities: ClassVar[frozenset[str]] = frozenset({"casadi", "mujoco"})

    def __init__(
        self,
        *,
        body_mass: float = 75.0,
        height: float = 1.75,
        parameter_file: str | None = None,
        name_prefix: str = "",
        toes: bool = False,
        tendons: Literal["rigid", "compliant"] = "rigid",
        contact: str = "default",
        foot_flat_angle: float | None = None,
        knee_stop: float | None = None,
        knee_stop_stiffness: float | None = None,
        pelvis_tilt_range: list[float] | None = None,
        metabolic_drive: Literal["excitation", "activation"] = "excitation",
    ) -> None:
        self.body_mass = body_mass
        self.height = height
        self.parameter_file = parameter_file
        self.name_prefix = name_prefix
        self.toes = toes
        self.tendons = tendons
        self.contact = contact
        self.foot_flat_angle = foot_flat_angle
        self.knee_stop = knee_stop
        self.knee_stop_stiffness = knee_stop_stiffness
        self.pelvis_tilt_range = pelvis_tilt_range
        self.metabolic_drive = metabolic_drive

    @classmethod
    def check_settings(cls, settings: Mapping[str, Any]) -> None:
        problem = _tilt_range_problem(settings.get("pelvis_tilt_range"))
        if problem:
            raise ValueError(problem)

    # ------------------------------------------------------------ parameters
    def parameter_path(self) -> Path:
        return Path(self.parameter_file) if self.parameter_file else default_parameter_file()

    def parameters(self) -> Parameters:
        """The scaled parameters (cached)."""
        if getattr(self, "params_", None) is None:
            self.params_ = load_parameters(
                self.parameter_path(), body_mass=self.body_mass, height=self.height, prefix=self.name_prefix,
                toes=self.toes, tendons=self.tendons, contact=self.contact,
                foot_flat_angle=self.foot_flat_angle, knee_stop=self.knee_stop,
                knee_stop_stiffness=self.knee_stop_stiffness, metabolic_drive=self.metabolic_drive,
            )
        return self.params_

    def _raw(self) -> dict[str, Any]:
        if getattr(self, "raw_", None) is None:
            self.raw_ = read_toml(self.parameter_path())
        return self.raw_

    def _pelvis_tilt_range(self, gait: dict[str, Any]) -> tuple[float, float]:
        """The pelvis-tilt bounds in rad: the setting (deg) or the parameter file's ``[gait]`` entry."""
        if self.pelvis_tilt_range is None:
            return tuple(float(v) for v in gait["pelvis_tilt_range"])  # type: ignore[return-value]
        problem = _tilt_range_problem(self.pelvis_tilt_range)
        if problem:
            raise InputError(f"gait2d: {problem}")
        lo, hi = (math.radians(float(v)) for v in self.pelvis_tilt_range)
        return (lo, hi)

    # ------------------------------------------------------------ names
    def _name(self, canonical: str) -> str:
        return f"{self.name_prefix}{canonical}"

    def coordinate_names(self) -> list[str]:
        return [self._name(c) for c in coordinates_for(toes=self.toes is True)]

    def muscle_names(self) -> list[str]:
        return [self._name(m) for m in muscle_names_from(self._raw())]

    def torque_actuator_names(self) -> list[str]:
        return [self._name(a) for a in torque_actuator_names_from(self._raw(), toes=self.toes is True)]

    def arm_actuator_names(self) -> list[str]:
        return [self._name(n) for n in torque_actuator_names_from(self._raw(), toes=self.toes is True) if n.startswith("arm_")]

    def muscle_state_names(self) -> list[str]:
        """Names of the extra muscle states: ``FTtilde_<muscle>`` with compliant tendons, none with rigid."""
        if self.tendons != "compliant":
            return []
        return [self._name(f"FTtilde_{m}") for m in muscle_names_from(self._raw())]

    @property
    def mirror(self) -> Mirror:
        """Left/right mirror map (:class:`~.mirror.Mirror`)."""
        return Mirror(
            tuple(self.coordinate_names()), tuple(self.muscle_names()), tuple(self.torque_actuator_names()),
            tuple(self.muscle_state_names()),
        )

    @property
    def weight(self) -> float:
        """Body weight in N (``body_mass * g``)."""
        g = float(self._raw().get("reference", {}).get("gravity", 9.81))
        return float(self.body_mass) * g

    def bounds(self) -> dict[str, tuple[float, float]]:
        """Coordinate bounds (rad or m), by coordinate name."""
        return dict(self.parameters().ranges)

    # ------------------------------------------------------------ contract
    def _layout(self) -> Layout:
        """The model contract's :class:`~paretogait.interfaces.Layout` (see ``[gait]`` in the parameter file)."""
        P = self.parameters()
        gait = self._raw().get("gait", {})
        n = P.name
        fwd, vert, orient = P.base_coordinates
        units = {fwd: "m", vert: "m"}
        coords = tuple(
            Variable(c, units.get(c, "rad"), *P.ranges[c], 1.0) for c in P.coordinates
        )
        try:
            base = FloatingBase(
                fwd, vert, orient, tuple(float(v) for v in gait["pelvis_height_range"]),
                self._pelvis_tilt_range(gait), P.root.name,
            )
        except KeyError as exc:
            raise InputError(f"gait2d parameter file {str(self.parameter_path())!r} lacks the entry gait.{exc.args[0]}") from None
        roles = {"hip": "hip_flexion", "knee": "knee_angle", "ankle": "ankle_angle", "shoulder": "arm_flex"}
        if self.toes:
            roles["mtp"] = "mtp_angle"
        feet = P.feet()
        sides = tuple(
            Side(
                side,
                {role: n(f"{c}_{side}") for role, c in roles.items()},
                {P.canonical(m.name)[:-2]: m.name for m in P.muscles if m.side == side},
                feet[side],
                f"grf_{side}",
            )
            for side in ("r", "l")
        )
        postures = {k: {n(c): float(v) for c, v in p.items()} for k, p in gait.get("postures", {}).items()}
        states, rates = (), ()
        if P.tendons == "compliant":
            tm = P.tendon_model
            lo, hi = (float(v) for v in tm["force_bounds"])
            rb = float(tm["rate_bound"])
            names = self.muscle_state_names()
            states = tuple(Variable(x, "1", lo, hi, float(tm["force_scale"])) for x in names)
            rates = tuple(Variable(f"{x}_dot", "1/s", -rb, rb, float(tm["rate_scale"])) for x in names)
        return Layout(
            coordinates=coords,
            muscles=tuple(m.name for m in P.muscles),
            torque_actuators=tuple(a.name for a in P.torque_actuators),
            actuated={a.name: a.coordinate for a in P.torque_actuators},
            base=base,
            sides=sides,
            joints={"lumbar": n("lumbar_extension")},
            body_mass=float(self.body_mass),
            gravity=float(P.gravity),
            contact_channels=("Fx", "Fy"),
            postures=postures,
            muscle_states=states,
            muscle_state_rates=rates,
            muscle_residuals=tuple(f"hill_{v.name}" for v in states),
        )

    def max_muscle_forces(self) -> Any:
        import numpy as np

        return np.array([m.max_isometric_force for m in self.parameters().muscles])

    def forward_view(self, *, timestep: float | None = None) -> Any:
        """The contract's forward view: the :class:`~.mjcf_view.MujocoView` (cached) or, for another
        ``timestep`` (s), a private one with that time step."""
        base = self.mujoco_view()
        if timestep is None or math.isclose(timestep, base.model.opt.timestep, rel_tol=0, abs_tol=1e-12):
            return base
        from .mjcf_view import MujocoView

        view = MujocoView(self.parameters(), self.casadi_view())
        view.model.opt.timestep = float(timestep)
        return view

    # ------------------------------------------------------------ views
    def casadi_view(self) -> Any:
        """The :class:`~.casadi_view.CasadiView` (``casadi.Function`` objects), cached."""
        if getattr(self, "casadi_view_", None) is None:
            from .casadi_view import build_casadi_view

            self.casadi_view_ = build_casadi_view(self.parameters())
        return self.casadi_view_

    def mujoco_view(self, *, locked: dict[str, float] | None = None) -> Any:
        """The :class:`~.mjcf_view.MujocoView`; ``locked`` welds coordinates at fixed angles.

        The unlocked view is cached; locked variants are built on each call.
        """
        from .mjcf_view import MujocoView

        if locked:
            return MujocoView(self.parameters(), self.casadi_view(), locked=locked)
        if getattr(self, "mujoco_view_", None) is None:
            self.mujoco_view_ = MujocoView(self.parameters(), self.casadi_view())
        return self.mujoco_view_

    def forward_step(self) -> Any:
        """The compiled forward force step (:class:`~.forward.ForwardStep`: the CasADi view's
        forces and activation dynamics as C), cached with the CasADi view; see :mod:`.forward`."""
        from .forward import forward_step

        return forward_step(self.casadi_view())

    def mjcf(self) -> str:
        """The MJCF XML text (builds nothing beyond the text)."""
        from .mjcf_view import build_mjcf

        return build_mjcf(self.parameters())

    # ------------------------------------------------------------ signals
    def _signals(self) -> dict[str, SignalInfo]:
        return planar_signals(tuple(self.coordinate_names()), tuple(self.muscle_names()),
                              tuple(self.torque_actuator_names()), tuple(self.arm_actuator_names()),
                              tuple(self.muscle_state_names()))

    def reference_maps(self) -> dict[str, ReferenceMap]:
        deg = math.pi / 180.0
        bw = self.weight
        m = float(self.body_mass)
        R = ReferenceMap
        n = self._name
        maps = [
            R("hip_flexion", "q", n("hip_flexion_r"), "deg", deg),
            R("knee_angle", "q", n("knee_angle_r"), "deg", deg),
            R("ankle_angle", "q", n("ankle_angle_r"), "deg", deg),
            R("pelvis_tilt", "q", n("pelvis_tilt"), "deg", deg),
            R("lumbar_extension", "q", n("lumbar_extension"), "deg", deg),
            R("grf_vertical", "grf_r", "Fy", "BW", bw),
            R("grf_ap", "grf_r", "Fx", "BW", bw),
            R("hip_moment", "tau", n("hip_flexion_r"), "N*m/kg", m),
            R("knee_moment", "tau", n("knee_angle_r"), "N*m/kg", m),
            R("ankle_moment", "tau", n("ankle_angle_r"), "N*m/kg", m),
        ]
        return {r.quantity: r for r in maps}

    def check(self) -> None:
        """Raise :class:`InputError` when a setting is invalid (loads the parameter file)."""
        self.parameters()
        if not self.muscle_names():
            raise InputError("gait2d: the parameter file defines no muscles")
