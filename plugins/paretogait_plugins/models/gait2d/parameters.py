"""Load ``parameters.toml`` and scale it to a subject (body mass, height).

Everything downstream (CasADi view, MJCF view) reads the :class:`Parameters`
built here, so the two views cannot disagree about a number.

Scaling (documented in ``data/models/gait2d/README.md``):

* segment masses: ``mass_fraction * body_mass`` (Winter 2009);
* segment lengths and COM positions: ``fraction * height`` (Winter), or Moco
  2D_gait.osim geometry times the segment scale factor ``s`` (thigh, shank,
  pelvis, foot: ``s_thigh = 0.245 H / |knee_in_femur_moco|``, ``s_shank =
  0.246 H / |ankle_in_tibia_moco|``; pelvis and torso geometry scale with the
  thigh, the foot with the shank);
* moments of inertia: ``m * (gyration_fraction * length)**2``, hence
  proportional to ``body_mass * height**2``;
* maximal isometric forces: ``F_moco * (body_mass / 62 kg)**(2/3)`` (62 kg is
  the mass of 2D_gait.osim; van der Krogt et al. 2016);
* optimal fibre and tendon slack lengths: times the ratio of the scaled to the
  Moco musculotendon length in the neutral pose (q = 0), as OpenSim's scale
  tool does.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from paretogait.errors import InputError

__all__ = [
    "COORDINATES",
    "SIDES",
    "TOE_COORDINATES",
    "Body",
    "Muscle",
    "Parameters",
    "PathPoint",
    "Sphere",
    "TorqueActuator",
    "load_parameters",
    "read_toml",
    "with_prefix",
]

SIDES = ("r", "l")

#: Coordinate order of the model (q, qdot, qddot, tau all use it).
COORDINATES: tuple[str, ...] = (
    "pelvis_tx",
    "pelvis_ty",
    "pelvis_tilt",
    "lumbar_extension",
    "hip_flexion_r",
    "knee_angle_r",
    "ankle_angle_r",
    "hip_flexion_l",
    "knee_angle_l",
    "ankle_angle_l",
    "arm_flex_r",
    "arm_flex_l",
)

#: Coordinates the ``toes`` variant appends (metatarsophalangeal joints, dorsiflexion positive).
TOE_COORDINATES: tuple[str, ...] = ("mtp_angle_r", "mtp_angle_l")


def coordinates_for(*, toes: bool) -> tuple[str, ...]:
    """Coordinate order of the model variant (the default order, then the toe joints)."""
    return COORDINATES + TOE_COORDINATES if toes else COORDINATES


@dataclass(frozen=True)
class Body:
    """A rigid segment of the planar tree.

    ``joint_pos`` is the joint centre in the parent frame (m); ``com`` the
    centre of mass in the body frame; ``inertia`` the moment of inertia about
    the COM and the z-axis (perpendicular to the sagittal plane), kg m^2.
    ``coordinate`` is the hinge coordinate (``None`` for the pelvis, whose
    three coordinates are pelvis_tx, pelvis_ty, pelvis_tilt).
    """

    name: str
    parent: str | None
    coordinate: str | None
    joint_pos: tuple[float, float]
    mass: float
    com: tuple[float, float]
    inertia: float


@dataclass(frozen=True)
class Sphere:
    name: str
    body: str
    pos: tuple[float, float]
    radius: float
    side: str


@dataclass(frozen=True)
class PathPoint:
    """A muscle path point fixed in ``body``, or moving with ``coordinate``.

    A moving point (the patella insertion of rectus femoris and vasti) is at
    ``(polyval(poly_x, q), polyval(poly_y, q))`` in ``body``'s frame.
    """

    body: str
    pos: tuple[float, float] = (0.0, 0.0)
    coordinate: str | None = None
    poly_x: tuple[float, ...] = ()
    poly_y: tuple[float, ...] = ()


@dataclass(frozen=True)
class Muscle:
    name: str
    side: str
    max_isometric_force: float
    optimal_fiber_length: float
    tendon_slack_length: float
    pennation_angle: float
    max_contraction_velocity: float
    slow_twitch: float
    mass: float
    path: tuple[PathPoint, ...]
    #: ``(path index, coordinate, lower, upper)``: a smooth conditional path
    #: point (see the parameter file); ``None`` when the path has none.
    conditional: tuple[int, str, float, float] | None = None
    #: De Groote 2016 tendon stiffness kT (``[tendons]``; used with compliant tendons)
    tendon_stiffness: float = 35.0

    def path_without_conditional(self) -> tuple[PathPoint, ...]:
        if self.conditional is None:
            return self.path
        k = self.conditional[0]
        return self.path[:k] + self.path[k + 1 :]


@dataclass(frozen=True)
class TorqueActuator:
    name: str
    coordinate: str
    max_torque: float
    time_constant: float


@dataclass
class Parameters:
    """The model, in SI units, scaled to ``body_mass`` and ``height``."""

    body_mass: float
    height: float
    gravity: float
    coordinates: tuple[str, ...]
    bodies: tuple[Body, ...]
    spheres: tuple[Sphere, ...]
    muscles: tuple[Muscle, ...]
    torque_actuators: tuple[TorqueActuator, ...]
    ranges: dict[str, tuple[float, float]]
    passive: dict[str, dict[str, Any]]
    contact: dict[str, float]
    muscle_model: dict[str, float]
    mujoco: dict[str, Any]
    scales: dict[str, float]
    source: str = ""
    raw: dict[str, Any] = field(default_factory=dict, repr=False)
    #: Prefix of every coordinate, body, sphere, muscle and actuator name
    #: (``Gait2D(name_prefix=...)``; "" for the parameter file's names).
    prefix: str = ""
    #: ``"rigid"`` or ``"compliant"`` (De Groote 2016 tendon force states, ``[tendons]``)
    tendons: str = "rigid"
    #: with compliant tendons: ``[tendons]`` bounds and scales of the states and their rates
    tendon_model: dict[str, Any] = field(default_factory=dict)
    #: ``"excitation"`` or ``"activation"``: the signal of the Bhargava rate's activation and
    #: maintenance heat (``Gait2D(metabolic_drive=...)``; README, "Metabolic rate")
    metabolic_drive: str = "excitation"

    # ------------------------------------------------------------ names
    def name(self, canonical: str) -> str:
        """The name of the parameter file's ``canonical`` coordinate/body/muscle in this model."""
        return self.prefix + canonical

    def canonical(self, name: str) -> str:
        """Inverse of :meth:`name`."""
        return name[len(self.prefix):] if self.prefix and name.startswith(self.prefix) else name

    @property
    def base_coordinates(self) -> tuple[str, str, str]:
        """(forward, vertical, orientation) coordinates of the floating pelvis."""
        return self.coordinates[0], self.coordinates[1], self.coordinates[2]

    @property
    def root(self) -> Body:
        return next(b for b in self.bodies if b.parent is None)

    def feet(self) -> dict[str, str]:
        """Side -> the foot: the body nearest the root among those carrying that side's spheres.

        Its origin is the ankle; with toes, the toe segment (a child of the foot)
        carries a sphere too, and the foot's contact is that of its subtree.
        """
        order = {b.name: i for i, b in enumerate(self.bodies)}
        out: dict[str, str] = {}
        for s in self.spheres:
            if s.side not in out or self._depth(s.body) < self._depth(out[s.side]) or (
                self._depth(s.body) == self._depth(out[s.side]) and order[s.body] < order[out[s.side]]
            ):
                out[s.side] = s.body
        return out

    def _depth(self, name: str) -> int:
        depth, b = 0, self.body(name)
        while b.parent is not None:
            depth, b = depth + 1, self.body(b.parent)
        return depth

    def children(self, name: str) -> list[str]:
        """Names of the bodies whose parent is ``name``."""
        return [b.name for b in self.bodies if b.parent == name]

    # ------------------------------------------------------------ look-ups
    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(name)

    def coordinate_index(self, name: str) -> int:
        return self.coordinates.index(name)

    @property
    def total_mass(self) -> float:
        return float(sum(b.mass for b in self.bodies))

    def muscle_names(self) -> list[str]:
        return [m.name for m in self.muscles]

    def torque_actuator_names(self) -> list[str]:
        return [a.name for a in self.torque_actuators]


def read_toml(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise InputError(f"gait2d parameter file {str(path)!r} does not exist")
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"gait2d parameter file {str(path)!r} is not valid TOML: {exc}") from None


def _vec(v: Any, what: str) -> np.ndarray:
    arr = np.asarray(v, dtype=float).ravel()
    if arr.size != 2:
        raise InputError(f"gait2d parameter {what} must be [x, y]; got {v!r}")
    return arr


def _t(v: np.ndarray) -> tuple[float, float]:
    return (float(v[0]), float(v[1]))


def muscle_names_from(raw: dict[str, Any]) -> list[str]:
    """Muscle names (``<muscle>_<side>``, right leg first) of a parsed file."""
    base = list(raw.get("muscles", {}))
    return [f"{m}_{s}" for s in SIDES for m in base]


def torque_actuator_names_from(raw: dict[str, Any], *, toes: bool = False) -> list[str]:
    names: list[str] = []
    coordinates = coordinates_for(toes=toes)
    for name, spec in raw.get("torque_actuators", {}).items():
        coord = spec.get("coordinate", name)
        if coord in coordinates:
            names.append(name)
        else:
            names.extend(f"{name}_{s}" for s in SIDES)
    return names


TENDONS = ("rigid", "compliant")
#: what drives the activation and maintenance heat of the Bhargava rate (``metabolic_drive``)
METABOLIC_DRIVES = ("excitation", "activation")


def sole_rotation(heel_ball: list[tuple[np.ndarray, float]], foot_flat_angle: float) -> tuple[np.ndarray, float]:
    """Pivot (foot frame, m) and angle (rad, + = toes up) that make the sole level at ``foot_flat_angle``.

    ``heel_ball``: the default heel and ball spheres as ``(centre in the foot
    frame, radius)``; the foot frame's origin is the ankle.  The sole is level
    when the two spheres' lowest points are at one height; with the foot
    rotated by the ankle angle ``phi`` that holds at one ``phi0`` (2D_gait.osim's
    spheres: +2.4 deg).  Rotating every sphere centre by ``delta = phi0 -
    foot_flat_angle`` about the point of the level sole below the ankle moves
    that angle to ``foot_flat_angle`` and keeps the ankle's height above a level
    floor in flat-footed stance (to within ``h (1 - cos delta)``, 0.4 mm for
    6 deg).
    """
    (ch, rh), (cb, rb) = ((np.asarray(c, dtype=float), float(r)) for c, r in heel_ball)
    d = ch - cb
    L = float(np.hypot(*d))
    alpha = math.atan2(d[1], d[0])
    # level: L sin(alpha + phi0) = rh - rb, on the branch with the heel behind the ball
    phi0 = math.pi - math.asin((rh - rb) / L) - alpha
    phi0 = (phi0 + math.pi) % (2 * math.pi) - math.pi

    def rot(a: float) -> np.ndarray:
        return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])

    # in the level posture (foot rotated by phi0): the heel's lowest point, then the
    # point of the level sole straight below the ankle, back in the foot frame
    low_heel = rot(phi0) @ ch - np.array([0.0, rh])
    pivot = rot(-phi0) @ np.array([0.0, low_heel[1]])
    return pivot, phi0 - math.radians(foot_flat_angle)


def load_parameters(
    path: str | Path, *, body_mass: float, height: float, prefix: str = "", toes: bool = False,
    tendons: str = "rigid", contact: str = "default", foot_flat_angle: float | None = None,
    knee_stop: float | None = None, metabolic_drive: str = "excitation",
    knee_stop_stiffness: float | None = None,
) -> Parameters:
    """Read the parameter file at ``path`` and scale it to the subject (names with ``prefix``).

    ``toes``: the variant with a metatarsophalangeal joint, a toe segment and a
    toe contact sphere per foot (the parameter file's ``[toes]`` table).
    ``tendons``: ``"rigid"`` or ``"compliant"`` (the ``[tendons]`` table).
    ``contact``: ``"default"`` (the ``[contact]`` table) or the name of a table
    ``[contact_models.<name>]`` (spheres, contact law and MuJoCo contact of a
    published foot, see the README, "Contact models").
    ``foot_flat_angle`` (deg): the ankle angle, all other joints at zero, at
    which the sole is level; the foot's contact spheres are rotated in the foot
    frame to make it so (:func:`sole_rotation`); ``None``: as the file gives them.
    ``knee_stop`` (deg, knee flexion negative): the knees' extension limit, which
    replaces the upper bound of the file's knee range (both views: the
    collocation bound and the MuJoCo joint limit); ``None``: the file's range.
    ``knee_stop_stiffness`` (N m/rad, with ``knee_stop``): the stop as a limit torque
    instead of a bound, ``-k * smax(q - q_stop)`` in the knee's passive torque (the
    file's range stays); ``None``: the bound.
    ``metabolic_drive``: ``"excitation"`` (Bhargava et al. 2004's u) or ``"activation"`` (Falisse
    et al. 2019's code), the signal of the metabolic rate's activation and maintenance heat.
    """
    if metabolic_drive not in METABOLIC_DRIVES:
        raise InputError(f"The 'metabolic_drive' parameter of gait2d must be one of {list(METABOLIC_DRIVES)}; "
                         f"got {metabolic_drive!r}")
    if not isinstance(toes, bool):
        raise InputError(f"The 'toes' parameter of gait2d must be true or false; got {toes!r}")
    if tendons not in TENDONS:
        raise InputError(f"The 'tendons' parameter of gait2d must be one of {list(TENDONS)}; got {tendons!r}")
    if not isinstance(contact, str) or not contact:
        raise InputError(f"The 'contact' parameter of gait2d must be a contact model name; got {contact!r}")
    if foot_flat_angle is not None and not (
            isinstance(foot_flat_angle, (int, float)) and math.isfinite(foot_flat_angle)
            and -30.0 <= foot_flat_angle <= 30.0):
        raise InputError(f"The 'foot_flat_angle' parameter of gait2d must be a number of degrees in "
                         f"[-30, 30]; got {foot_flat_angle!r}")
    if knee_stop is not None and not (
            isinstance(knee_stop, (int, float)) and not isinstance(knee_stop, bool) and math.isfinite(knee_stop)
            and -30.0 <= knee_stop <= 10.0):
        raise InputError(f"The 'knee_stop' parameter of gait2d must be a number of degrees in [-30, 10] "
                         f"(knee flexion negative); got {knee_stop!r}")
    if knee_stop_stiffness is not None:
        if knee_stop is None:
            raise InputError("The 'knee_stop_stiffness' parameter of gait2d needs 'knee_stop' (the angle "
                             "where the limit torque starts)")
        if not (isinstance(knee_stop_stiffness, (int, float)) and not isinstance(knee_stop_stiffness, bool)
                and math.isfinite(knee_stop_stiffness) and 0.0 < knee_stop_stiffness <= 1e5):
            raise InputError(f"The 'knee_stop_stiffness' parameter of gait2d must be a number of N m/rad "
                             f"in (0, 1e5]; got {knee_stop_stiffness!r}")
    for what, value in (("body_mass", body_mass), ("height", height)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InputError(f"The {what!r} parameter of gait2d must be > 0; got {value!r}")
    if not (isinstance(prefix, str) and (prefix == "" or prefix.replace("_", "").isalnum())):
        raise InputError(f"The 'name_prefix' parameter of gait2d must be letters, digits and '_'; got {prefix!r}")
    raw = read_toml(path)
    models = raw.get("contact_models", {})
    if contact != "default" and contact not in models:
        known = ", ".join(["default", *models])
        raise InputError(f"The 'contact' parameter of gait2d must be one of {known}; got {contact!r}")
    try:
        P = _build(raw, float(body_mass), float(height), str(path), toes=toes, contact=contact,
                   foot_flat_angle=None if foot_flat_angle is None else float(foot_flat_angle),
                   knee_stop=None if knee_stop is None else float(knee_stop),
                   knee_stop_stiffness=None if knee_stop_stiffness is None else float(knee_stop_stiffness))
        if tendons == "compliant":
            P = _compliant_tendons(P, raw["tendons"])
        P.metabolic_drive = metabolic_drive
        return with_prefix(P, prefix)
    except KeyError as exc:
        raise InputError(f"gait2d parameter file {str(path)!r} lacks the entry {exc}") from None


def _build(raw: dict[str, Any], M: float, H: float, source: str, *, toes: bool = False,
           contact: str = "default", foot_flat_angle: float | None = None,
           knee_stop: float | None = None, knee_stop_stiffness: float | None = None) -> Parameters:
    coordinates = coordinates_for(toes=toes)
    seg = raw["segments"]
    moco = raw["moco"]
    g = float(raw["reference"].get("gravity", 9.81))

    knee_moco = _vec(moco["knee_in_femur"], "moco.knee_in_femur")
    ankle_moco = _vec(moco["ankle_in_tibia"], "moco.ankle_in_tibia")
    hip_moco = _vec(moco["hip_in_pelvis"], "moco.hip_in_pelvis")
    lumbar_moco = _vec(moco["lumbar_in_pelvis"], "moco.lumbar_in_pelvis")
    calcn_moco = _vec(moco["calcn_in_talus"], "moco.calcn_in_talus")

    L_thigh = seg["thigh"]["length_fraction"] * H
    L_shank = seg["shank"]["length_fraction"] * H
    L_arm = seg["arm"]["length_fraction"] * H
    s_thigh = L_thigh / float(np.linalg.norm(knee_moco))
    s_shank = L_shank / float(np.linalg.norm(ankle_moco))
    s_pelvis = s_thigh
    s_foot = s_shank
    scales = {"thigh": s_thigh, "shank": s_shank, "pelvis": s_pelvis, "foot": s_foot, "torso": s_pelvis}

    # Frames: pelvis origin at the hip centre; femur origin at the hip; tibia
    # origin at the knee; foot (talus) origin at the ankle; torso origin at
    # the lumbar joint; arm origin at the shoulder.  x forward, y up.
    knee = s_thigh * knee_moco
    ankle = s_shank * ankle_moco
    lumbar = s_pelvis * (lumbar_moco - hip_moco)

    def moco_point(body: str, p: np.ndarray) -> np.ndarray:
        """A point given in a 2D_gait.osim body frame, in our body frame, scaled."""
        if body == "pelvis":
            return s_pelvis * (p - hip_moco)
        if body == "femur":
            return s_thigh * p
        if body == "tibia":
            return s_shank * p
        if body == "calcn":
            return s_foot * (calcn_moco + p)
        raise InputError(f"gait2d: unknown Moco body {body!r} in a muscle path")

    def moco_point_unscaled(body: str, p: np.ndarray) -> np.ndarray:
        if body == "pelvis":
            return p - hip_moco
        if body == "calcn":
            return calcn_moco + p
        return p

    # ---------------------------------------------------------- contact
    spheres_raw = raw["contact"]["spheres"]
    sphere_local = {
        name: moco_point("calcn", _vec(s["location_moco"], f"contact.spheres.{name}"))
        for name, s in spheres_raw.items()
    }
    ball_name = "ball" if "ball" in sphere_local else list(sphere_local)[-1]
    ball = sphere_local[ball_name]

    # ---------------------------------------------------------- bodies
    def inertia(m: float, rg: float) -> float:
        return m * rg * rg

    torso = seg["torso"]
    pelvis = seg["pelvis"]
    m_pelvis = pelvis["mass_fraction"] * M
    m_torso = torso["mass_fraction"] * M
    m_thigh = seg["thigh"]["mass_fraction"] * M
    m_shank = seg["shank"]["mass_fraction"] * M
    m_foot = seg["foot"]["mass_fraction"] * M
    m_arm = seg["arm"]["mass_fraction"] * M
    shoulder_above_hip = (torso["shoulder_height_fraction"] - torso["hip_height_fraction"]) * H
    shoulder = np.array([-lumbar[0], shoulder_above_hip - lumbar[1]])
    foot_len = float(np.linalg.norm(ball))

    bodies: list[Body] = [
        Body(
            "pelvis",
            None,
            None,
            (0.0, 0.0),
            m_pelvis,
            _t(s_pelvis * _vec(pelvis["com_moco"], "segments.pelvis.com_moco")),
            inertia(m_pelvis, s_pelvis * pelvis["gyration_moco"]),
        ),
        Body(
            "torso",
            "pelvis",
            "lumbar_extension",
            _t(lumbar),
            m_torso,
            _t(s_pelvis * _vec(torso["com_moco"], "segments.torso.com_moco")),
            inertia(m_torso, s_pelvis * torso["gyration_moco"]),
        ),
    ]
    for side in SIDES:
        bodies += [
            Body(
                f"femur_{side}",
                "pelvis",
                f"hip_flexion_{side}",
                (0.0, 0.0),
                m_thigh,
                _t(seg["thigh"]["com_fraction"] * knee),
                inertia(m_thigh, seg["thigh"]["gyration_fraction"] * L_thigh),
            ),
            Body(
                f"tibia_{side}",
                f"femur_{side}",
                f"knee_angle_{side}",
                _t(knee),
                m_shank,
                _t(seg["shank"]["com_fraction"] * ankle),
                inertia(m_shank, seg["shank"]["gyration_fraction"] * L_shank),
            ),
            Body(
                f"foot_{side}",
                f"tibia_{side}",
                f"ankle_angle_{side}",
                _t(ankle),
                m_foot,
                _t(seg["foot"]["com_fraction"] * ball),
                inertia(m_foot, seg["foot"]["gyration_fraction"] * foot_len),
            ),
        ]
    for side in SIDES:
        bodies.append(
            Body(
                f"arm_{side}",
                "torso",
                f"arm_flex_{side}",
                _t(shoulder),
                m_arm,
                (0.0, -seg["arm"]["com_fraction"] * L_arm),
                inertia(m_arm, seg["arm"]["gyration_fraction"] * L_arm),
            )
        )

    toe_spheres_raw = raw["toes"]["spheres"] if toes else {}
    contact_raw = raw["contact"]
    if contact != "default":
        # a contact model: its spheres replace the default ones; the foot segment
        # (mass, COM, inertia: from the default ball sphere above) is unchanged
        contact_raw = contact_model_spec(raw, contact)
        spheres_raw, toe_spheres_raw = _contact_model_spheres(contact_raw, raw, toes=toes)
        sphere_local = {
            name: moco_point("calcn", _vec(s["location_moco"], f"contact_models.{contact}.spheres.{name}"))
            for name, s in spheres_raw.items()
        }
    rotate_sole = None
    if foot_flat_angle is not None:
        heel_ball = [(moco_point("calcn", _vec(raw["contact"]["spheres"][n]["location_moco"], n)),
                      float(raw["contact"]["spheres"][n]["radius"])) for n in ("heel", "ball")]
        pivot, delta = sole_rotation(heel_ball, foot_flat_angle)
        c, s_ = math.cos(delta), math.sin(delta)
        rot = np.array([[c, -s_], [s_, c]])

        def rotate_sole(p: Any) -> np.ndarray:
            """A point of the sole (foot frame, toes straight) rotated with the sole."""
            return pivot + rot @ (np.asarray(p, float) - pivot)

        sphere_local = {name: rotate_sole(p) for name, p in sphere_local.items()}
    spheres_list = [
        Sphere(f"{name}_{side}", f"foot_{side}", _t(sphere_local[name]), float(s["radius"]), side)
        for side in SIDES
        for name, s in spheres_raw.items()
    ]
    if toes:
        bodies, spheres_list = _add_toes(raw, bodies, spheres_list, s_foot, calcn_moco, toe_spheres_raw)
        if rotate_sole is not None:
            # the toe spheres move with the sole: rotated where they are with the toes straight,
            # then given again in the toe frame (origin at the MTP joint, which stays)
            mtp = s_foot * (calcn_moco + _vec(raw["toes"]["mtp_in_calcn"], "toes.mtp_in_calcn"))
            spheres_list = [replace(sp, pos=_t(rotate_sole(mtp + np.asarray(sp.pos, float)) - mtp))
                            if sp.body.startswith("toes_") else sp for sp in spheres_list]
    spheres = tuple(sorted(spheres_list, key=lambda sp: SIDES.index(sp.side)))  # stable: per side

    # ---------------------------------------------------------- ranges, passive
    coords_raw = raw["coordinates"]

    def coord_entry(c: str) -> dict[str, Any]:
        if c in coords_raw:
            return coords_raw[c]
        base = c.rsplit("_", 1)[0]
        return coords_raw[base]

    ranges: dict[str, tuple[float, float]] = {}
    passive: dict[str, dict[str, Any]] = {}
    for c in coordinates:
        entry = coord_entry(c)
        lo, hi = (float(v) for v in entry["range"])
        is_knee = knee_stop is not None and c.rsplit("_", 1)[0] == "knee_angle"
        if is_knee and knee_stop_stiffness is None:
            hi = math.radians(knee_stop)  # the knee's extension limit (model option; README, "Knee stop")
        if not lo < hi:
            raise InputError(f"gait2d: range of {c!r} must be [lower, upper] with lower < upper")
        ranges[c] = (lo, hi)
        if "passive_k" in entry:
            passive[c] = {
                "k": tuple(float(v) for v in entry["passive_k"]),
                "theta": tuple(float(v) for v in entry["passive_theta"]),
                "damping": float(entry.get("damping", 0.0)),
            }
            if "stiffness" in entry:  # a linear spring about q = 0 (the MTP joint)
                passive[c]["stiffness"] = float(entry["stiffness"])
            if entry.get("forward_joint_passive", False):
                # the forward view applies this joint's linear stiffness and damping as MuJoCo
                # joint stiffness/damping (damping integrated implicitly), not through forward_forces
                passive[c]["forward_joint_passive"] = True
        if is_knee and knee_stop_stiffness is not None:
            # the stop as a limit torque from knee_stop on (README, "Knee stop")
            passive.setdefault(c, {"k": (0.0, 0.0, 0.0, 0.0), "theta": (0.0, 0.0), "damping": 0.0})
            passive[c]["stop"] = (math.radians(knee_stop), float(knee_stop_stiffness))

    # ---------------------------------------------------------- actuators
    actuators: list[TorqueActuator] = []
    for name, spec in raw.get("torque_actuators", {}).items():
        coord = spec.get("coordinate", name)
        targets = [(name, coord)] if coord in coordinates else [
            (f"{name}_{s}", f"{coord}_{s}") for s in SIDES
        ]
        for act_name, c in targets:
            if c not in coordinates:
                raise InputError(f"gait2d: torque actuator {name!r} names unknown coordinate {c!r}")
            actuators.append(
                TorqueActuator(act_name, c, float(spec["max_torque"]), float(spec["time_constant"]))
            )

    # ---------------------------------------------------------- muscles
    mm = {k: float(v) for k, v in raw["muscle_model"].items()}
    pat = raw.get("patella", {})
    knots = np.asarray(pat.get("knee_knots", []), dtype=float)
    degree = int(pat.get("degree", 4))
    pat_scale = float(pat.get("scale", 1.0))

    def patella_poly(name: str, s: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        spec = pat[name]
        px = np.polyfit(knots, s * pat_scale * np.asarray(spec["x"], dtype=float), degree)
        py = np.polyfit(knots, s * pat_scale * np.asarray(spec["y"], dtype=float), degree)
        return tuple(float(v) for v in px), tuple(float(v) for v in py)

    f_scale = (M / float(moco["total_mass"])) ** (2.0 / 3.0)
    muscles: list[Muscle] = []
    from .skeleton import neutral_path_length  # local: needs only numpy

    for side in SIDES:
        for base, spec in raw["muscles"].items():
            pts: list[PathPoint] = []
            pts_moco: list[PathPoint] = []
            for body, x, y in spec["path"]:
                if body.startswith("patella_"):
                    key = body[len("patella_"):]
                    px, py = patella_poly(key, s_shank)
                    px0, py0 = patella_poly(key, 1.0)
                    pts.append(PathPoint(f"tibia_{side}", coordinate=f"knee_angle_{side}", poly_x=px, poly_y=py))
                    pts_moco.append(PathPoint(f"tibia_{side}", coordinate=f"knee_angle_{side}", poly_x=px0, poly_y=py0))
                    continue
                p = np.array([float(x), float(y)])
                our_body = {"pelvis": "pelvis", "femur": f"femur_{side}", "tibia": f"tibia_{side}", "calcn": f"foot_{side}"}[body]
                pts.append(PathPoint(our_body, _t(moco_point(body, p))))
                pts_moco.append(PathPoint(our_body, _t(moco_point_unscaled(body, p))))
            conditional = None
            if "conditional" in spec:
                k_c, coord_c, lo_c, hi_c = spec["conditional"]
                k_c = int(k_c)
                if not 0 < k_c < len(pts) - 1:
                    raise InputError(f"gait2d muscle {base!r}: conditional point index {k_c} must be inside the path")
                coord_c = f"{coord_c}_{side}" if f"{coord_c}_{side}" in coordinates else coord_c
                if coord_c not in coordinates:
                    raise InputError(f"gait2d muscle {base!r}: unknown coordinate {coord_c!r}")
                conditional = (k_c, coord_c, float(lo_c), float(hi_c))
                if not (conditional[2] <= 0.0 <= conditional[3]):  # inactive in the neutral pose
                    pts_neutral = pts[:k_c] + pts[k_c + 1 :]
                    pts_moco = pts_moco[:k_c] + pts_moco[k_c + 1 :]
                else:
                    pts_neutral = pts
            else:
                pts_neutral = pts
            # Musculotendon length ratio (scaled / Moco geometry) in the neutral pose.
            L_ours = neutral_path_length(pts_neutral, {"knee": knee, "ankle": ankle})
            L_moco = neutral_path_length(pts_moco, {"knee": knee_moco, "ankle": ankle_moco})
            ratio = L_ours / L_moco
            fmax = float(spec["max_isometric_force"]) * f_scale
            lopt = float(spec["optimal_fiber_length"]) * ratio
            muscles.append(
                Muscle(
                    name=f"{base}_{side}",
                    side=side,
                    max_isometric_force=fmax,
                    optimal_fiber_length=lopt,
                    tendon_slack_length=float(spec["tendon_slack_length"]) * ratio,
                    pennation_angle=float(spec["pennation_angle"]),
                    max_contraction_velocity=float(spec["max_contraction_velocity"]),
                    slow_twitch=float(spec["slow_twitch"]),
                    # muscle mass = PCSA * density * l_opt, PCSA = F_max / sigma
                    mass=fmax / mm["specific_tension"] * mm["muscle_density"] * lopt,
                    path=tuple(pts),
                    conditional=conditional,
                )
            )

    contact_law = {k: float(v) for k, v in contact_raw.items() if not isinstance(v, dict)}
    missing = sorted(k for k, v in raw["contact"].items() if not isinstance(v, dict) and k not in contact_law)
    if missing:
        raise InputError(f"gait2d contact model {contact!r} lacks the contact-law entries {', '.join(missing)}")
    mujoco = dict(raw.get("mujoco", {}))
    mujoco.update(contact_raw.get("mujoco", {}) if contact != "default" else {})
    return Parameters(
        body_mass=M,
        height=H,
        gravity=g,
        coordinates=coordinates,
        bodies=tuple(bodies),
        spheres=spheres,
        muscles=tuple(muscles),
        torque_actuators=tuple(actuators),
        ranges=ranges,
        passive=passive,
        contact=contact_law,
        muscle_model=mm,
        mujoco=mujoco,
        scales=scales,
        source=source,
        raw=raw,
    )


def contact_model_spec(raw: dict[str, Any], name: str) -> dict[str, Any]:
    """The table ``[contact_models.<name>]`` of the parameter file ``raw``, its spheres resolved.

    ``spheres_from = "<other>"`` takes the spheres of ``[contact_models.<other>]``
    (which must give its own), so a model that changes only the law (stiffness,
    damping, friction) does not write the foot twice; such a table may not give
    spheres of its own.  The result has no ``spheres_from`` entry.
    """
    models = raw.get("contact_models", {})
    if name not in models:
        raise InputError(f"gait2d has no contact model {name!r}; known: {', '.join(['default', *models])}")
    spec = dict(models[name])
    source = spec.pop("spheres_from", None)
    if source is None:
        if "spheres" not in spec:
            raise InputError(f"gait2d contact model {name!r} gives neither 'spheres' nor 'spheres_from'")
        return spec
    if "spheres" in spec:
        raise InputError(f"gait2d contact model {name!r}: give either 'spheres' or 'spheres_from', not both")
    if not isinstance(source, str) or source not in models or source == name:
        raise InputError(f"gait2d contact model {name!r}: 'spheres_from' must name another contact model "
                         f"({', '.join(m for m in models if m != name)}); got {source!r}")
    if "spheres" not in models[source]:
        raise InputError(f"gait2d contact model {name!r}: 'spheres_from' names {source!r}, which gives no "
                         f"spheres of its own")
    spec["spheres"] = models[source]["spheres"]
    return spec


def _contact_model_spheres(
    spec: dict[str, Any], raw: dict[str, Any], *, toes: bool
) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, Any]]]:
    """(foot spheres in the Moco calcn frame, toe-segment spheres in the Moco toes frame) of a contact model.

    A sphere is given either in the calcn frame (``location_moco``) or in the
    toes frame (``location_toes_moco``, origin at the MTP joint).  Without the
    toes variant the toes are welded to the foot at ``[toes] mtp_in_calcn`` (as
    in the source models), so a toes-frame sphere is moved into the calcn frame.
    """
    mtp = _vec(raw["toes"]["mtp_in_calcn"], "toes.mtp_in_calcn")
    foot: dict[str, dict[str, Any]] = {}
    toe: dict[str, dict[str, Any]] = {}
    for name, s in spec["spheres"].items():
        if ("location_moco" in s) == ("location_toes_moco" in s):
            raise InputError(f"gait2d contact sphere {name!r}: give exactly one of location_moco, location_toes_moco")
        radius = float(s["radius"])
        if not radius > 0.0:
            raise InputError(f"gait2d contact sphere {name!r}: radius must be > 0; got {radius!r}")
        if "location_moco" in s:
            foot[name] = {"location_moco": list(_vec(s["location_moco"], name)), "radius": radius}
        elif toes:
            toe[name] = {"location_moco": list(_vec(s["location_toes_moco"], name)), "radius": radius}
        else:
            foot[name] = {"location_moco": list(mtp + _vec(s["location_toes_moco"], name)), "radius": radius}
    return foot, toe


def _add_toes(
    raw: dict[str, Any], bodies: list[Body], spheres: list[Sphere], s_foot: float, calcn_moco: np.ndarray,
    toe_spheres: dict[str, dict[str, Any]],
) -> tuple[list[Body], list[Sphere]]:
    """The toes variant: split each foot into the foot proper and a toe segment on an MTP pin joint.

    The toe segment (joint centre, mass, COM, moment of inertia) is 2D_gait.osim's
    ``toes_r`` body, scaled with the foot (mass: the toes' share of 2D_gait.osim's
    talus + calcn + toes).  The foot proper takes the rest, placed so that with
    the toes straight (q_mtp = 0) foot and toes together have the default foot's
    mass, centre of mass and moment of inertia: the variant changes only what the
    joint adds.  ``toe_spheres`` (name -> location_moco, radius) are given in the Moco toes frame.
    """
    spec = raw["toes"]
    mtp = s_foot * (calcn_moco + _vec(spec["mtp_in_calcn"], "toes.mtp_in_calcn"))
    share = float(spec["mass_moco"]) / float(spec["foot_mass_moco"])
    if not 0.0 < share < 1.0:
        raise InputError("gait2d: toes.mass_moco must be between 0 and toes.foot_mass_moco")
    com_toes_local = s_foot * _vec(spec["com_moco"], "toes.com_moco")
    gyration = s_foot * math.sqrt(float(spec["izz_moco"]) / float(spec["mass_moco"]))
    out: list[Body] = []
    toes_bodies: list[Body] = []
    for b in bodies:
        if not b.name.startswith("foot_"):
            out.append(b)
            continue
        side = b.name[len("foot_"):]
        m_all, c_all, i_all = b.mass, np.asarray(b.com), b.inertia
        m_t = share * m_all
        c_t = mtp + com_toes_local
        i_t = m_t * gyration**2
        m_f = m_all - m_t
        c_f = (m_all * c_all - m_t * c_t) / m_f
        i_f = i_all - (i_t + m_t * float(np.sum((c_t - c_all) ** 2))) - m_f * float(np.sum((c_f - c_all) ** 2))
        if i_f <= 0.0:
            raise InputError("gait2d: the toe segment leaves the foot proper no positive moment of inertia")
        out.append(replace(b, mass=m_f, com=_t(c_f), inertia=i_f))
        toes_bodies.append(
            Body(f"toes_{side}", b.name, f"mtp_angle_{side}", _t(mtp), m_t, _t(com_toes_local), i_t)
        )
    toe_spheres_list = [
        Sphere(f"{name}_{side}", f"toes_{side}", _t(s_foot * _vec(sp["location_moco"], f"toes.spheres.{name}")),
               float(sp["radius"]), side)
        for side in SIDES
        for name, sp in toe_spheres.items()
    ]
    return out + toes_bodies, spheres + toe_spheres_list


def _compliant_tendons(P: Parameters, spec: dict[str, Any]) -> Parameters:
    """``P`` with compliant tendons: each muscle's kT from ``[tendons]`` (generic ``stiffness``
    times the muscle's ``stiffness_factor``, 1 when not listed)."""
    factors = {str(k): float(v) for k, v in spec.get("stiffness_factor", {}).items()}
    unknown = sorted(set(factors) - {m.name[:-2] for m in P.muscles})
    if unknown:
        raise InputError(f"gait2d [tendons] stiffness_factor names unknown muscles {unknown}")
    kT = float(spec["stiffness"])
    model = {k: spec[k] for k in ("force_bounds", "force_scale", "rate_bound", "rate_scale")}
    if not (kT > 0 and all(f > 0 for f in factors.values())):
        raise InputError("gait2d [tendons]: stiffness and every stiffness_factor must be > 0")
    muscles = tuple(replace(m, tendon_stiffness=kT * factors.get(m.name[:-2], 1.0)) for m in P.muscles)
    return replace(P, muscles=muscles, tendons="compliant", tendon_model=model)


def with_prefix(P: Parameters, prefix: str) -> Parameters:
    """``P`` with ``prefix`` before every coordinate, body, sphere, muscle and actuator name.

    The physics is unchanged (a renamed model is the same model): this is
    what the contract tests use to show that no solver depends on gait2d's names.
    """
    if not prefix:
        return P

    def n(name: str | None) -> str | None:
        return None if name is None else prefix + name

    def point(p: PathPoint) -> PathPoint:
        return replace(p, body=n(p.body), coordinate=n(p.coordinate))

    muscles = tuple(
        replace(
            m, name=n(m.name), path=tuple(point(p) for p in m.path),
            conditional=None if m.conditional is None else (m.conditional[0], n(m.conditional[1]), *m.conditional[2:]),
        )
        for m in P.muscles
    )
    return replace(
        P,
        coordinates=tuple(n(c) for c in P.coordinates),
        bodies=tuple(replace(b, name=n(b.name), parent=n(b.parent), coordinate=n(b.coordinate)) for b in P.bodies),
        spheres=tuple(replace(s, name=n(s.name), body=n(s.body)) for s in P.spheres),
        muscles=muscles,
        torque_actuators=tuple(replace(a, name=n(a.name), coordinate=n(a.coordinate)) for a in P.torque_actuators),
        ranges={n(k): v for k, v in P.ranges.items()},
        passive={n(k): v for k, v in P.passive.items()},
        prefix=prefix,
    )
