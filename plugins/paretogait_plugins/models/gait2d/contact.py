"""Smooth Hunt-Crossley sphere/ground contact, differentiable everywhere.

The normal force follows Simbody/OpenSim's ``SmoothSphereHalfSpaceForce``
(Serrancoli et al. 2019, used by Falisse et al. 2019 and Moco's 2D example),
with the ground the plane y = 0 and indentation ``d = r - y_c``:

    k   = E^(2/3) / 2
    F_H = 4/3 k sqrt(r k) (d^2 + cf)^(3/4) (1/2 + 1/2 tanh(bd d))
    F_N = F_H (1 + 3/2 c ddot) (1/2 + 1/2 tanh(bv (ddot + 2 / (3 c))))

The friction replaces Simbody's ``min(v/vt, 1)`` (not differentiable at
``v = vt``) by ``tanh(v / vt)``:

    F_T = -F_N [ (mu_d + 2 (mu_s - mu_d) / (1 + (v/vt)^2)) tanh(v / vt) + mu_v v ]

with ``v`` the slip velocity of the contact point.  As in Simbody, the force
acts at the point midway between the sphere's deepest point and the ground,
``(x_c, -d/2)``.  ``-F_T v`` (>= 0: the friction opposes the slip) is the power
the friction dissipates.
"""

from __future__ import annotations

from typing import Any

__all__ = ["sphere_force"]


def sphere_force(
    centre: Any, v_centre: Any, omega: Any, radius: float, p: dict[str, float]
) -> tuple[Any, Any, Any, Any]:
    """Force (2-vector, on the sphere), application point, indentation and slip velocity.

    ``centre``/``v_centre`` are the sphere centre position and velocity
    (world), ``omega`` the angular velocity of its body, ``p`` the contact
    parameters of the parameter file.
    """
    import casadi as ca

    E = p["stiffness"]
    c = p["dissipation"]
    cf = p["constant_contact_force"]
    bd = p["hertz_smoothing"]
    bv = p["hunt_crossley_smoothing"]
    vt = p["transition_velocity"]
    mus, mud, muv = p["static_friction"], p["dynamic_friction"], p["viscous_friction"]

    depth = radius - centre[1]
    depth_rate = -v_centre[1]
    k = 0.5 * E ** (2.0 / 3.0)
    fH = (4.0 / 3.0) * k * (radius * k) ** 0.5 * (depth * depth + cf) ** 0.75
    fH = fH * (0.5 + 0.5 * ca.tanh(bd * depth))
    fN = fH * (1.0 + 1.5 * c * depth_rate) * (0.5 + 0.5 * ca.tanh(bv * (depth_rate + 2.0 / (3.0 * c))))
    point = ca.vertcat(centre[0], -0.5 * depth)
    # slip velocity of the body point at `point`: v_c + omega x (point - centre)
    lever = point[1] - centre[1]
    v_slip = v_centre[0] - omega * lever
    vr = v_slip / vt
    mu = (mud + 2.0 * (mus - mud) / (1.0 + vr * vr)) * ca.tanh(vr) + muv * v_slip
    fT = -fN * mu
    return ca.vertcat(fT, fN), point, depth, v_slip
