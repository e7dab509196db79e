"""Planar kinematics and inverse dynamics of the gait2d skeleton (CasADi SX).

Conventions: x forward, y up, every hinge a rotation about +z (z pointing to
the subject's right, OpenSim's convention), so that a positive angle is
hip flexion, knee extension, ankle dorsiflexion, lumbar extension, shoulder
flexion and posterior pelvis tilt.  A body's absolute angle is the sum of
the coordinates from the pelvis down to it.

The inverse dynamics is Kane's method on the tree: with ``c_b(q)`` the COM of
body ``b`` and ``theta_b(q)`` its angle,

    tau = sum_b  J_b^T m_b (a_b - g) + Jtheta_b^T I_b alpha_b  -  sum_k J_k^T f_k

where ``a_b = J_b qddot + d(J_b qdot)/dq qdot`` and ``f_k`` are external
forces at body-fixed points (the contact points).  ``tau`` is the generalized
force the joints (and, for the pelvis, a residual) must supply; with
``f = 0`` it equals MuJoCo's ``qfrc_inverse`` on the generated MJCF.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .parameters import Parameters, PathPoint

__all__ = ["Kinematics", "neutral_path_length"]


def neutral_path_length(points: Sequence[PathPoint], joints: Mapping[str, np.ndarray]) -> float:
    """Length of a path in the neutral pose (all coordinates 0), NumPy only.

    At q = 0 every body frame is aligned with the pelvis; the femur origin is
    the hip (pelvis origin), the tibia origin is ``joints['knee']`` and the
    foot origin ``joints['knee'] + joints['ankle']``.
    """
    world = []
    for p in points:
        body = p.body.rsplit("_", 1)[0] if p.body != "pelvis" else "pelvis"
        origin = {
            "pelvis": np.zeros(2),
            "femur": np.zeros(2),
            "tibia": np.asarray(joints["knee"], float),
            "foot": np.asarray(joints["knee"], float) + np.asarray(joints["ankle"], float),
        }[body]
        if p.coordinate is not None:
            local = np.array([np.polyval(p.poly_x, 0.0), np.polyval(p.poly_y, 0.0)])
        else:
            local = np.asarray(p.pos, float)
        world.append(origin + local)
    return float(sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(world)))


def _rot(ca: Any, theta: Any, p: Any) -> Any:
    c, s = ca.cos(theta), ca.sin(theta)
    return ca.vertcat(c * p[0] - s * p[1], s * p[0] + c * p[1])


def _polyval(coeffs: Sequence[float], x: Any) -> Any:
    out = 0 * x + coeffs[0]
    for c in coeffs[1:]:
        out = out * x + c
    return out


class Kinematics:
    """Symbolic kinematics for one symbol vector ``q`` (SX).

    ``floating=False`` builds the same tree with the pelvis fixed at the
    origin and zero tilt: muscle paths use it, so that musculotendon lengths
    depend on the joint angles only (their derivative with respect to the
    pelvis coordinates is structurally zero).
    """

    def __init__(self, params: Parameters, q: Any, *, floating: bool = True) -> None:
        import casadi as ca

        self.ca = ca
        self.params = params
        self.q = q
        idx = {c: i for i, c in enumerate(params.coordinates)}
        self.theta: dict[str, Any] = {}
        self.origin: dict[str, Any] = {}
        for b in params.bodies:
            if b.parent is None:
                if floating:
                    fwd, vert, orient = params.base_coordinates
                    self.origin[b.name] = ca.vertcat(q[idx[fwd]], q[idx[vert]])
                    self.theta[b.name] = q[idx[orient]]
                else:
                    self.origin[b.name] = ca.SX.zeros(2)
                    self.theta[b.name] = ca.SX(0)
                continue
            parent_theta = self.theta[b.parent]
            self.origin[b.name] = self.origin[b.parent] + _rot(ca, parent_theta, ca.DM(b.joint_pos))
            self.theta[b.name] = parent_theta + q[idx[b.coordinate]]

    def point(self, body: str, local: Any) -> Any:
        """World position of a point given in ``body``'s frame."""
        return self.origin[body] + _rot(self.ca, self.theta[body], local)

    def path_point(self, p: PathPoint) -> Any:
        ca = self.ca
        if p.coordinate is None:
            return self.point(p.body, ca.DM(p.pos))
        qk = self.q[self.params.coordinate_index(p.coordinate)]
        return self.point(p.body, ca.vertcat(_polyval(p.poly_x, qk), _polyval(p.poly_y, qk)))

    def com(self, body: str) -> Any:
        return self.point(body, self.ca.DM(self.params.body(body).com))

    def whole_body_com(self) -> Any:
        total = self.params.total_mass
        acc = self.ca.SX.zeros(2)
        for b in self.params.bodies:
            acc += b.mass * self.com(b.name)
        return acc / total


def inverse_dynamics_expr(
    params: Parameters,
    q: Any,
    qdot: Any,
    qddot: Any,
    points: Sequence[tuple[str, Any]] = (),
    forces: Sequence[Any] = (),
) -> Any:
    """Generalized forces for ``(q, qdot, qddot)`` and external point forces.

    ``points[k] = (body, world_position_expr)`` is where ``forces[k]`` (a
    2-vector, world frame) acts; the point is treated as fixed in ``body``
    at this instant (its Jacobian is the body's station Jacobian).
    """
    import casadi as ca

    kin = Kinematics(params, q)
    g = ca.DM([0.0, -params.gravity])
    tau = ca.SX.zeros(q.shape[0])
    for b in params.bodies:
        c = kin.com(b.name)
        Jc = ca.jacobian(c, q)
        vc = ca.mtimes(Jc, qdot)
        ac = ca.mtimes(Jc, qddot) + ca.mtimes(ca.jacobian(vc, q), qdot)
        Jt = ca.jacobian(kin.theta[b.name], q)
        alpha = ca.mtimes(Jt, qddot)
        tau += ca.mtimes(Jc.T, b.mass * (ac - g)) + Jt.T * (b.inertia * alpha)
    for (body, p), f in zip(points, forces):
        tau -= ca.mtimes(station_jacobian(kin, body, p).T, f)
    return tau


def station_jacobian(kin: Kinematics, body: str, p: Any) -> Any:
    """Jacobian (2 x nq) of a point instantaneously fixed in ``body`` at world ``p``."""
    ca = kin.ca
    q = kin.q
    o = kin.origin[body]
    Jo = ca.jacobian(o, q)
    Jt = ca.jacobian(kin.theta[body], q)
    d = p - o
    # v = v_o + omega x d  (planar: omega x d = omega * (-d_y, d_x))
    return Jo + ca.mtimes(ca.vertcat(-d[1], d[0]), Jt)
