"""Hill-type muscles with De Groote et al. (2016) curves and rigid tendons.

De Groote F, Kinney AL, Rao AV, Fregly BJ (2016). Evaluation of direct
collocation optimal control problem formulations for solving the muscle
redundancy problem. Ann Biomed Eng 44:2922-2936.

Rigid tendon (as OpenSim Moco's 2D_gait.osim, ``ignore_tendon_compliance``):
the fibre length follows from the musculotendon length ``l_MT`` through the
constant-thickness pennation model,

    l_M cos(alpha) = l_MT - l_TS,      l_M sin(alpha) = l_opt sin(alpha_opt)

so ``l_M = sqrt((l_MT - l_TS)^2 + (l_opt sin alpha_opt)^2)`` (smooth), the
fibre velocity is ``v_M = v_MT cos(alpha)`` and the force along the tendon

    F = F_max (a f_L(l~) f_V(v~) + f_PE(l~) + beta v~) cos(alpha),

with ``l~ = l_M / l_opt``, ``v~ = v_M / (v_max l_opt)`` and fibre damping
``beta``.  Moment arms are ``r = -dl_MT/dq`` (computed by differentiating the
path, so they are consistent with the lengths by construction) and the joint
torques ``tau = R^T F``.

All functions here take and return CasADi expressions (SX); they also accept
plain floats.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "activation_rate",
    "active_force_length",
    "force_velocity",
    "passive_force_length",
    "tendon_force_length",
]

# De Groote 2016, supplementary material (Gaussian sums, etc.).
_B1 = (0.815, 0.433, 0.100)
_B2 = (1.055, 0.717, 1.000)
_B3 = (0.162, -0.030, 0.354)
_B4 = (0.063, 0.200, 0.000)
_KPE = 4.0
_E0 = 0.6
_D1, _D2, _D3, _D4 = -0.318, -8.149, -0.374, 0.886
_C1, _C2, _C3 = 0.200, 0.995, 0.250


def _ca() -> Any:
    import casadi as ca

    return ca


def active_force_length(lM: Any) -> Any:
    """Normalised active force-length multiplier f_L(l~) (sum of three Gaussians)."""
    ca = _ca()
    out = 0
    for b1, b2, b3, b4 in zip(_B1, _B2, _B3, _B4):
        out = out + b1 * ca.exp(-0.5 * (lM - b2) ** 2 / (b3 + b4 * lM) ** 2)
    return out


def passive_force_length(lM: Any) -> Any:
    """Normalised passive fibre force f_PE(l~) = (exp(kPE (l~ - 1) / e0) - 1) / (exp(kPE) - 1)."""
    ca = _ca()
    return (ca.exp(_KPE * (lM - 1.0) / _E0) - 1.0) / (ca.exp(_KPE) - 1.0)


def force_velocity(vM: Any) -> Any:
    """Force-velocity multiplier f_V(v~), v~ in [-1, 1] (negative = shortening)."""
    ca = _ca()
    x = _D2 * vM + _D3
    return _D1 * ca.log(x + ca.sqrt(x * x + 1.0)) + _D4


def tendon_force_length(lT: Any, strain_at_one: float = 0.049) -> Any:
    """Normalised tendon force f_T(l~_T) = c1 exp(kT (l~_T - c2)) - c3 of De Groote 2016.

    Not used by the rigid-tendon dynamics; exposed so that tendon strain can
    be checked and for a compliant-tendon variant.
    """
    ca = _ca()
    # kT such that f_T = 1 at the given strain (35 at 4.9 %, as in De Groote 2016)
    kT = ca.log((1.0 + _C3) / _C1) / (1.0 + strain_at_one - _C2)
    return _C1 * ca.exp(kT * (lT - _C2)) - _C3


def activation_rate(e: Any, a: Any, tau_act: float, tau_deact: float, b: float) -> Any:
    """Smooth first-order activation dynamics of De Groote et al. 2016 (eqs. 1-2).

    da/dt = [ f / (tau_act (0.5 + 1.5 a)) + (1 - f) (0.5 + 1.5 a) / tau_deact ] (e - a),
    f = 0.5 + 0.5 tanh(b (e - a)).
    """
    ca = _ca()
    f = 0.5 + 0.5 * ca.tanh(b * (e - a))
    return (f / (tau_act * (0.5 + 1.5 * a)) + (1.0 - f) * (0.5 + 1.5 * a) / tau_deact) * (e - a)
