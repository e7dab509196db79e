"""The MuJoCo view of gait2d: an MJCF model generated from the same parameters.

The MJCF has the same bodies, masses, COMs and inertias, joint axes, ranges
and contact spheres as the CasADi view.  Axes: MuJoCo's x is our x
(forward), MuJoCo's z is our y (up); our hinge axis +z (subject's right)
is MuJoCo's -y, so every hinge has ``axis="0 -1 0"`` and the joint angles
are identical in both views.  ``qpos`` is ordered by MuJoCo's depth-first
body order, not ours: convert with :meth:`MujocoView.q_to_qpos` /
:meth:`MujocoView.qpos_to_q` (and the ``qvel`` twins).

Actuation.  MuJoCo's built-in muscle (rigid tendon, no pennation, its own
piecewise force-length/velocity curves) is not the documented De Groote
model, and MuJoCo's ``general`` actuators cannot express it.  The forward
simulation therefore computes our muscle forces with the CasADi view's
``forward_forces`` Function (the very expressions collocation uses) and
applies ``tau = R^T F + tau_passive`` through ``data.qfrc_applied``
(:meth:`MujocoView.apply_forces`), except the linear spring and damper of a
coordinate marked ``forward_joint_passive`` (the toes variant's MTP joints),
which are MuJoCo joint ``stiffness``/``damping`` (``data.qfrc_passive``, the
damping integrated implicitly by MuJoCo's Euler integrator).  Muscle activations
are integrated by :class:`Simulator` with the CasADi view's ``activation_dynamics``
(explicit Euler at the MuJoCo time step); the reflex solver's compiled loop uses the
same functions generated as C (:mod:`.forward`).  The torque actuators (lumbar,
arms) are MuJoCo ``general`` actuators with ``dyntype="filter"``: first-order
excitation-to-activation dynamics with the same time constant and
``gain = max_torque``, exactly the CasADi view's equations.

Contact: the same spheres, with MuJoCo's soft contact (``solref``,
``solimp``, Coulomb friction from the parameter file) instead of the smooth
Hunt-Crossley law.  Default contact: MuJoCo's default ``solref``/``solimp``, a
stiffer pair than the CasADi view's (see the README).  A contact model with
``[contact_models.<name>.mujoco] stiffness``/``damping`` (N/m, N s/m) is
calibrated to the CasADi view's law (README, "Contact models").  At rest a
MuJoCo constraint row carries ``aref / R`` with ``aref = -b v - k imp r``
(penetration ``r``, impedance ``imp`` of ``solimp``) and ``R = (1 - imp) / imp * A``
(measured, MuJoCo 4.1, ``w`` the sphere body's translational ``body_invweight0``):
with the elliptic cone (``[mujoco] cone = "elliptic"``) one normal row with
``A = w`` and two friction rows with ``A = w / impratio``, so the normal force is
``(k imp r + b v) imp / ((1 - imp) w)`` and slow slip is resisted by
``b impratio imp / ((1 - imp) w)`` per unit slip velocity; with the default
pyramidal cone four edge rows with ``A = 2 mu^2 (1 + mu^2) w`` (normal force
``4 (k imp r + b v) imp / ((1 - imp) 2 mu^2 (1 + mu^2) w)``).  Each sphere
therefore gets ``k = stiffness c``, ``b = damping c`` with ``c = w`` (elliptic)
or ``c = mu^2 (1 + mu^2) w / 2`` (pyramidal), written as the direct-form
``solref = (-k dmax^2, -b dmax)`` (MuJoCo: ``k = -solref[0] / dmax^2``,
``b = -solref[1] / dmax``), and ``priority = 1`` (a sphere/floor pair uses the
sphere's values): the normal force ``(stiffness imp r + damping v) imp / (1 - imp)``
then depends on no mass.  ``w`` is read from a first compile of the same model.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import quoteattr

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .casadi_view import CasadiView
    from .parameters import Parameters

__all__ = ["MujocoView", "Simulator", "build_mjcf"]

#: Lateral offsets (MuJoCo y, m) of the legs and arms: visual only, they do
#: not change planar dynamics (every hinge axis is along y).
_LATERAL = {"femur_r": -0.09, "femur_l": 0.09, "arm_r": -0.2, "arm_l": 0.2}
_COLOURS = {"r": "0.8 0.3 0.3 1", "l": "0.3 0.3 0.8 1", "": "0.7 0.7 0.7 1"}


def _f(x: float) -> str:
    return repr(float(x))


def _vec3(p: tuple[float, float], lateral: float = 0.0) -> str:
    return f"{_f(p[0])} {_f(lateral)} {_f(p[1])}"


def build_mjcf(params: Parameters, *, locked: dict[str, float] | None = None) -> str:
    """MJCF XML for the model.

    ``locked`` maps coordinate names (hinges only) to fixed angles: those
    joints are removed and the child body is welded at that angle, which
    makes a rigid body of the locked chain (the drop test uses it).
    """
    locked = dict(locked or {})
    unknown = set(locked) - set(params.coordinates)
    if unknown:
        raise ValueError(f"cannot lock unknown coordinates {sorted(unknown)}")
    if "stiffness" not in params.mujoco:
        return _mjcf(params, locked, None)
    return _mjcf(params, locked, calibrated_solref(params, _mjcf(params, locked, None)))


def calibrated_solref(params: Parameters, xml: str) -> dict[str, tuple[float, float]]:
    """Sphere name -> direct-form ``solref`` giving ``[mujoco] stiffness``/``damping`` (N/m, N s/m).

    ``xml``: the model compiled once to read each sphere body's ``body_invweight0``.
    """
    import mujoco

    from paretogait.errors import InputError

    mj = params.mujoco
    dmax = float(mj["solimp"][1])
    stiffness, damping = float(mj["stiffness"]), float(mj["damping"])
    if not (stiffness > 0.0 and damping >= 0.0):
        raise InputError(f"gait2d MuJoCo contact: stiffness must be > 0 and damping >= 0; got {stiffness}, {damping}")
    mu = float(mj.get("friction", 0.8))
    # normal-force regulariser per unit w: elliptic cone one normal row (1); pyramidal four edges (mu^2 (1 + mu^2) / 2)
    per_w = 1.0 if mj.get("cone", "pyramidal") == "elliptic" else mu * mu * (1.0 + mu * mu) / 2.0
    m = mujoco.MjModel.from_xml_string(xml)
    out: dict[str, tuple[float, float]] = {}
    for s in params.spheres:
        c = per_w * float(m.body_invweight0[m.body(s.body).id, 0])
        out[s.name] = (-stiffness * c * dmax * dmax, -damping * c * dmax)
    return out


def _mjcf(params: Parameters, locked: dict[str, float], sphere_solref: dict[str, tuple[float, float]] | None) -> str:
    P = params
    mj = P.mujoco
    solref = " ".join(_f(v) for v in mj.get("solref", [0.02, 1.0]))
    solimp = " ".join(_f(v) for v in mj.get("solimp", [0.9, 0.95, 0.001, 0.5, 2.0]))
    # calibrated contact: the sphere's solref is used (a sphere/floor pair takes the parameters of the
    # geom of higher priority)
    priority = ' priority="1"' if sphere_solref is not None else ""
    mu = _f(mj.get("friction", 0.8))
    children: dict[str | None, list[Any]] = {}
    for b in P.bodies:
        children.setdefault(b.parent, []).append(b)
    lines: list[str] = []
    out = lines.append

    out('<mujoco model="gait2d">')
    out('  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>')
    cone = ""  # a calibrated contact model may ask for the elliptic cone and a friction impedance ratio
    if "cone" in mj:
        cone = f' cone={quoteattr(str(mj["cone"]))} impratio={quoteattr(_f(mj.get("impratio", 1.0)))}'
    out(
        f'  <option timestep={quoteattr(_f(mj.get("timestep", 0.001)))} '
        f'integrator={quoteattr(str(mj.get("integrator", "Euler")))} gravity="0 0 {_f(-P.gravity)}"{cone}/>'
    )
    out("  <default>")
    out('    <geom contype="0" conaffinity="0" group="1"/>')
    out('    <joint armature="0" damping="0"/>')
    out("  </default>")
    out("  <worldbody>")
    out(
        f'    <geom name="floor" type="plane" size="50 2 0.1" contype="0" conaffinity="1" group="0" '
        f'friction="{mu} 0.005 0.0001" solref="{solref}" solimp="{solimp}" rgba="0.9 0.9 0.9 1"/>'
    )
    out('    <light pos="0 -3 3" dir="0 1 -1"/>')

    def side_of(name: str) -> str:
        return name[-1] if name[-2:] in ("_r", "_l") else ""

    def emit(b: Any, depth: int) -> None:
        ind = "  " * depth
        attrs = f'name="{b.name}" pos="{_vec3(b.joint_pos, _LATERAL.get(P.canonical(b.name), 0.0))}"'
        if b.coordinate is not None and b.coordinate in locked:
            th = float(locked[b.coordinate])
            attrs += f' quat="{_f(math.cos(th / 2))} 0 {_f(-math.sin(th / 2))} 0"'
        out(f"{ind}<body {attrs}>")
        if b.parent is None:
            fwd, vert, orient = P.base_coordinates
            for c, kind, axis in ((fwd, "slide", "1 0 0"), (vert, "slide", "0 0 1"), (orient, "hinge", "0 -1 0")):
                if c in locked:
                    raise ValueError("the pelvis coordinates cannot be locked")
                rng = ""
                if kind == "hinge":
                    lo, hi = P.ranges[c]
                    rng = f' range="{_f(lo)} {_f(hi)}"'
                out(f'{ind}  <joint name="{c}" type="{kind}" axis="{axis}"{rng}/>')
        elif b.coordinate not in locked:
            lo, hi = P.ranges[b.coordinate]
            spec = P.passive.get(b.coordinate, {})
            extra = ""
            if spec.get("forward_joint_passive"):  # spring and damper as MuJoCo's (implicit damping)
                extra = f' stiffness="{_f(spec.get("stiffness", 0.0))}" damping="{_f(spec["damping"])}"'
            out(f'{ind}  <joint name="{b.coordinate}" type="hinge" axis="0 -1 0" range="{_f(lo)} {_f(hi)}"{extra}/>')
        I = b.inertia
        out(
            f'{ind}  <inertial pos="{_vec3(b.com)}" mass="{_f(b.mass)}" '
            f'diaginertia="{_f(I)} {_f(I)} {_f(I)}"/>'
        )
        rgba = _COLOURS[side_of(b.name)]
        kids = children.get(b.name, [])
        ends = [k.joint_pos for k in kids] or [(2 * b.com[0], 2 * b.com[1])]
        for end in ends:
            if math.hypot(*end) > 1e-6:
                out(
                    f'{ind}  <geom type="capsule" size="0.03" fromto="0 0 0 {_vec3(end)}" rgba="{rgba}"/>'
                )
        for s in P.spheres:
            if s.body == b.name:
                ref = solref if sphere_solref is None else " ".join(_f(v) for v in sphere_solref[s.name])
                out(
                    f'{ind}  <geom name="{s.name}" type="sphere" size="{_f(s.radius)}" pos="{_vec3(s.pos)}" '
                    f'contype="1" conaffinity="0" condim="3" group="0" friction="{mu} 0.005 0.0001" '
                    f'solref="{ref}" solimp="{solimp}"{priority} rgba="0.2 0.2 0.2 1"/>'
                )
        for k in kids:
            emit(k, depth + 1)
        out(f"{ind}</body>")

    for root in children[None]:
        emit(root, 2)
    out("  </worldbody>")
    acts = [a for a in P.torque_actuators if a.coordinate not in locked]
    if acts:
        out("  <actuator>")
        for a in acts:
            out(
                f'    <general name="{a.name}" joint="{a.coordinate}" dyntype="filter" '
                f'dynprm="{_f(a.time_constant)}" gaintype="fixed" gainprm="{_f(a.max_torque)}" '
                f'biastype="none" ctrllimited="true" ctrlrange="-1 1"/>'
            )
        out("  </actuator>")
    # Net contact force on each foot (MuJoCo's contact sensor): what the
    # compiled forward simulation reads as the foot's GRF.
    feet = list(dict.fromkeys(P.feet().values()))
    if feet:
        out("  <sensor>")
        for f in feet:
            # a foot with a child (the toes variant's toe segment): the contact of its subtree
            which = "subtree1" if P.children(f) else "body1"
            out(f'    <contact name="grf_{f}" {which}="{f}" data="force" reduce="netforce" num="1"/>')
        out("  </sensor>")
    out("</mujoco>")
    return "\n".join(lines) + "\n"


class MujocoView:
    """An MJCF model of gait2d, its ``mujoco.MjModel`` and our <-> MuJoCo maps.

    Attributes: ``xml`` (the MJCF text), ``model`` (``mujoco.MjModel``),
    ``qpos_index``/``dof_index`` (where each of our coordinates sits in
    ``qpos``/``qvel``), ``sphere_geoms`` (sphere name -> geom id),
    ``actuator_names`` (MuJoCo actuators: the torque actuators, ctrl =
    torque excitation in [-1, 1], act = torque activation).
    """

    def __init__(self, params: Parameters, casadi_view: CasadiView, *, locked: dict[str, float] | None = None) -> None:
        import mujoco

        self.params = params
        self.casadi = casadi_view
        self.locked = dict(locked or {})
        self.xml = build_mjcf(params, locked=self.locked)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        m = self.model
        self.coordinate_names = [c for c in params.coordinates if c not in self.locked]
        self.qpos_index = np.array([m.jnt_qposadr[m.joint(c).id] for c in self.coordinate_names], dtype=int)
        self.dof_index = np.array([m.jnt_dofadr[m.joint(c).id] for c in self.coordinate_names], dtype=int)
        self._ours = np.array([params.coordinate_index(c) for c in self.coordinate_names], dtype=int)
        self.sphere_geoms = {s.name: m.geom(s.name).id for s in params.spheres}
        self.sphere_side = {m.geom(s.name).id: s.side for s in params.spheres}
        self.actuator_names = [m.actuator(i).name for i in range(m.nu)]
        # ---- the forward-view contract (paretogait.interfaces.ForwardView), in layout order
        nq_all = len(params.coordinates)
        self.qpos_address = np.full(nq_all, -1, dtype=np.int64)
        self.qvel_address = np.full(nq_all, -1, dtype=np.int64)
        self.qpos_address[self._ours] = self.qpos_index
        self.qvel_address[self._ours] = self.dof_index
        feet = params.feet()
        self.sides = [s for s in ("r", "l") if s in feet]
        self.foot_bodies = np.array([m.body(feet[s]).id for s in self.sides], dtype=np.int64)
        self.root_body = int(m.body(params.root.name).id)
        self.contact_sensors = np.array(
            [m.sensor_adr[m.sensor(f"grf_{feet[s]}").id] for s in self.sides], dtype=np.int64
        )
        self.contact_geom_side = np.full(m.ngeom, -1, dtype=np.int64)
        for gid, side in self.sphere_side.items():
            self.contact_geom_side[gid] = self.sides.index(side)
        self._locked_q = np.zeros(len(params.coordinates))
        for c, v in self.locked.items():
            self._locked_q[params.coordinate_index(c)] = v
        # Zero-copy evaluation of forward_forces (CasADi FunctionBuffer): about
        # 13 us per call against about 50 us for a plain call on NumPy arrays.
        nq, nm = len(params.coordinates), len(params.muscles)
        self.n_states = casadi_view.muscle_state_dynamics.numel_out(0)  # extra muscle states (compliant tendons)
        self._q, self._qd, self._a = self._locked_q.copy(), np.zeros(nq), np.zeros(nm)
        self._s = np.zeros(self.n_states)
        self._tau, self._F = np.zeros(nq), np.zeros(nm)
        buf, self._eval = casadi_view.forward_forces.buffer()
        for i, arr in enumerate((self._q, self._qd, self._a, self._s)):
            if arr.size:
                buf.set_arg(i, memoryview(arr))
        buf.set_res(0, memoryview(self._tau))
        buf.set_res(1, memoryview(self._F))
        self._buffer = buf

    # ------------------------------------------------------------ maps
    def q_to_qpos(self, q: np.ndarray) -> np.ndarray:
        """Our ``q`` (length 12) -> MuJoCo ``qpos`` (locked coordinates dropped)."""
        q = np.asarray(q, dtype=float)
        out = np.zeros(self.model.nq)
        out[self.qpos_index] = q[self._ours]
        return out

    def qpos_to_q(self, qpos: np.ndarray) -> np.ndarray:
        """MuJoCo ``qpos`` -> our ``q`` (locked coordinates at their locked value)."""
        q = self._locked_q.copy()
        q[self._ours] = np.asarray(qpos, dtype=float)[self.qpos_index]
        return q

    def qdot_to_qvel(self, qdot: np.ndarray) -> np.ndarray:
        qdot = np.asarray(qdot, dtype=float)
        out = np.zeros(self.model.nv)
        out[self.dof_index] = qdot[self._ours]
        return out

    def qvel_to_qdot(self, qvel: np.ndarray) -> np.ndarray:
        qd = np.zeros(len(self.params.coordinates))
        qd[self._ours] = np.asarray(qvel, dtype=float)[self.dof_index]
        return qd

    # ------------------------------------------------------------ forces
    def applied_forces(self, qpos: np.ndarray, qvel: np.ndarray, a: np.ndarray,
                       s: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(``qfrc`` in MuJoCo dof order, muscle forces F) for activations ``a`` and muscle states ``s``.

        ``qfrc`` = muscle torques ``R^T F`` + passive joint torques, from the
        CasADi view's ``forward_forces``.  Not thread safe (shared buffers).
        """
        self._q[self._ours] = np.asarray(qpos)[self.qpos_index]
        self._qd[self._ours] = np.asarray(qvel)[self.dof_index]
        self._a[:] = a
        if self.n_states:
            self._s[:] = s
        self._eval()
        qfrc = np.zeros(self.model.nv)
        qfrc[self.dof_index] = self._tau[self._ours]
        return qfrc, self._F.copy()

    def apply_forces(self, data: Any, a: np.ndarray, s: np.ndarray | None = None) -> np.ndarray:
        """Write muscle + passive torques for activations ``a`` (muscle states ``s``) into
        ``data.qfrc_applied``; return F."""
        qfrc, F = self.applied_forces(data.qpos, data.qvel, a, s)
        data.qfrc_applied[:] = qfrc
        return F

    def contact_forces(self, data: Any) -> dict[str, np.ndarray]:
        """World-frame ground reaction forces ``[Fx, Fy]`` per sphere and per foot."""
        import mujoco

        per_sphere = {name: np.zeros(2) for name in self.sphere_geoms}
        names = {gid: name for name, gid in self.sphere_geoms.items()}
        f6 = np.zeros(6)
        for i in range(data.ncon):
            con = data.contact[i]
            g1, g2 = int(con.geom1), int(con.geom2)
            if g1 in names:
                gid, sign = g1, -1.0
            elif g2 in names:
                gid, sign = g2, 1.0
            else:
                continue
            mujoco.mj_contactForce(self.model, data, i, f6)
            frame = np.asarray(con.frame).reshape(3, 3)
            world = sign * frame.T @ f6[:3]  # force on the sphere
            per_sphere[names[gid]] += world[[0, 2]]
        out = dict(per_sphere)
        for side in ("r", "l"):
            out[f"grf_{side}"] = sum(
                (per_sphere[s.name] for s in self.params.spheres if s.side == side), np.zeros(2)
            )
        return out

    def forward_step(self) -> Any:
        """The contract's compiled force step (:class:`~.forward.ForwardStep`: the CasADi view's forces and
        activation dynamics generated as C), built once per CasADi view (views of one model share it)."""
        from .forward import forward_step

        return forward_step(self.casadi)

    def simulator(self) -> Simulator:
        return Simulator(self)


class Simulator:
    """Forward simulation of gait2d in MuJoCo with the documented muscle model.

    State: MuJoCo ``data`` (q, qdot, torque-actuator activations in
    ``data.act``) plus the muscle activations ``a`` and the extra muscle
    states ``s`` (compliant tendons: F~T; empty with rigid tendons), NumPy.
    ``step(e, e_torque)`` advances one MuJoCo time step: forces from the
    current state and activations, ``mj_step``, then explicit Euler on the De
    Groote activation dynamics and then the CasADi view's ``muscle_state_step``
    on ``s`` (at the new posture and activations, as the reflex kernel).
    """

    def __init__(self, view: MujocoView) -> None:
        import mujoco

        self.view = view
        self.model = view.model
        self.data = mujoco.MjData(view.model)
        self.a = np.full(len(view.params.muscles), 0.01)
        self.s = np.zeros(view.n_states)
        self.F = np.zeros(len(view.params.muscles))
        self._mj_step = mujoco.mj_step
        nm = len(view.params.muscles)
        self._e, self._a_in, self._adot = np.zeros(nm), np.zeros(nm), np.zeros(nm)
        fn = view.casadi.activation_dynamics
        buf, self._adot_eval = fn.buffer()
        buf.set_arg(fn.index_in("e"), memoryview(self._e))
        buf.set_arg(fn.index_in("a"), memoryview(self._a_in))
        buf.set_res(fn.index_out("adot"), memoryview(self._adot))
        self._adot_buffer = buf

    def reset(
        self,
        q: np.ndarray,
        qdot: np.ndarray | None = None,
        a: np.ndarray | None = None,
        a_torque: np.ndarray | None = None,
        s: np.ndarray | None = None,
    ) -> None:
        """``s``: the extra muscle states; ``None``: the CasADi view's ``muscle_state_initial``."""
        import mujoco

        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.view.q_to_qpos(q)
        if qdot is not None:
            self.data.qvel[:] = self.view.qdot_to_qvel(qdot)
        self.a = np.full(len(self.view.params.muscles), 0.01) if a is None else np.array(a, dtype=float)
        if s is not None:
            self.s = np.array(s, dtype=float).reshape(self.view.n_states)
        elif self.view.n_states:
            self.s = np.asarray(self.view.casadi.muscle_state_initial(
                q=self.q, qdot=self.qdot, a=self.a)["s"], dtype=float).ravel()
        else:
            self.s = np.zeros(0)
        if a_torque is not None and self.model.na:
            self.data.act[:] = a_torque
        mujoco.mj_forward(self.model, self.data)

    def activation_rate(self, e: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The CasADi view's ``activation_dynamics`` (De Groote 2016) at ``(e, a)`` (zero-copy buffer)."""
        self._e[:] = e
        self._a_in[:] = a
        self._adot_eval()
        return self._adot.copy()

    def step(self, e: np.ndarray, e_torque: np.ndarray | None = None, *,
             forces: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """One step; ``forces``: ``(qfrc, F)`` of :meth:`MujocoView.applied_forces` at the
        current state and activations, when the caller has already computed them."""
        d = self.data
        if forces is None:
            self.F = self.view.apply_forces(d, self.a, self.s)
        else:
            d.qfrc_applied[:] = forces[0]
            self.F = forces[1]
        if e_torque is not None:
            d.ctrl[:] = e_torque
        self._mj_step(self.model, d)
        self.a = self.a + self.model.opt.timestep * self.activation_rate(np.asarray(e, dtype=float), self.a)
        if self.view.n_states:  # at the new posture and activations, as the reflex kernel
            dt = self.model.opt.timestep
            self.s = self.s + dt * np.asarray(self.view.casadi.muscle_state_step(
                q=self.q, qdot=self.qdot, a=self.a, s=self.s, dt=dt)["sdot"], dtype=float).ravel()

    @property
    def q(self) -> np.ndarray:
        return self.view.qpos_to_q(self.data.qpos)

    @property
    def qdot(self) -> np.ndarray:
        return self.view.qvel_to_qdot(self.data.qvel)
