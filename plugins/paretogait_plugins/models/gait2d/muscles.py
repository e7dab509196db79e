"""Hill-type muscles with De Groote et al. (2016) curves, rigid or compliant tendons.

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

Compliant tendon (De Groote 2016, "implicit formulation with the tendon force
as a state"; gait2d's ``tendons = "compliant"``): the normalised tendon force
``F~T`` is a muscle state, the tendon length follows from the inverse tendon
curve ``l_T = l_TS l~T(F~T)``, the fibre length from ``l_M cos(alpha) = l_MT -
l_T`` and the same pennation model, the fibre velocity from ``v_M = cos(alpha)
(v_MT - v_T)`` with ``v_T = l_TS dF~T/dt / f_T'(l~T)``, and the Hill
equilibrium

    a f_L(l~) f_V(v~) + f_PE(l~) + beta v~ - F~T / cos(alpha) = 0

holds (an implicit residual in collocation, solved for ``v~`` in forward
simulation: :func:`solve_fibre_velocity`).  The tendon force is ``F = F_max F~T``.
Rigid and compliant tendons give the same force when the tendon is stiff
(tested).

All functions here take and return CasADi expressions (SX); they also accept
plain floats.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "activation_rate",
    "active_force_length",
    "compliant_fibre",
    "fibre_force",
    "force_velocity",
    "force_velocity_inverse",
    "force_velocity_slope",
    "hill_residual",
    "passive_force_length",
    "rigid_fibre",
    "solve_fibre_velocity",
    "tendon_force_length",
    "tendon_length",
    "tendon_shift",
    "tendon_stiffness_slope",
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


def force_velocity_slope(vM: Any) -> Any:
    """d f_V / d v~ (> 0)."""
    ca = _ca()
    x = _D2 * vM + _D3
    return _D1 * _D2 / ca.sqrt(x * x + 1.0)


def tendon_shift(kT: Any, kT_reference: float = 35.0) -> Any:
    """Shift added to f_T so that f_T(1) is that of ``kT_reference`` for any ``kT``.

    PredSim ``PreProcessing/getShift.m``: ``shift = (c1 exp(35 (1 - c2)) - c3) -
    (c1 exp(kT (1 - c2)) - c3)``; 0 for ``kT = 35``.
    """
    ca = _ca()
    return _C1 * ca.exp(kT_reference * (1.0 - _C2)) - _C1 * ca.exp(kT * (1.0 - _C2))


def tendon_force_length(lT: Any, kT: Any = 35.0, shift: Any = 0.0) -> Any:
    """Normalised tendon force f_T(l~_T) = c1 exp(kT (l~_T - c2)) - c3 + shift (De Groote 2016).

    ``kT`` 35 (generic): f_T = 1 at 4.7 % strain; ``kT`` 17.5 with
    ``shift = tendon_shift(17.5)`` (PredSim gait1018's triceps surae): at 9.9 %.
    """
    ca = _ca()
    return _C1 * ca.exp(kT * (lT - _C2)) - _C3 + shift


def tendon_length(fT: Any, kT: Any = 35.0, shift: Any = 0.0) -> Any:
    """Inverse of :func:`tendon_force_length`: l~_T = log((f_T + c3 - shift) / c1) / kT + c2.

    Defined for ``f_T > shift - c3`` (about -0.25): the curve's asymptote.
    """
    ca = _ca()
    return ca.log((fT + _C3 - shift) / _C1) / kT + _C2


def tendon_stiffness_slope(fT: Any, kT: Any = 35.0, shift: Any = 0.0) -> Any:
    """d f_T / d l~_T at the tendon force ``fT``: kT (f_T + c3 - shift) (> 0)."""
    return kT * (fT + _C3 - shift)


def compliant_fibre(lMT: Any, vMT: Any, fT: Any, fT_dot: Any, *, lts: Any, width: Any, kT: Any,
                    shift: Any) -> tuple[Any, Any, Any]:
    """Fibre length, cos(alpha) and fibre velocity (m, 1, m/s) of a compliant musculotendon unit.

    ``fT`` is the normalised tendon force, ``fT_dot`` its time derivative (1/s);
    constant-thickness pennation (``width = l_opt sin(alpha_opt)``).
    """
    ca = _ca()
    lT = lts * tendon_length(fT, kT, shift)
    vT = lts * fT_dot / tendon_stiffness_slope(fT, kT, shift)
    lM_cos = lMT - lT
    lM = ca.sqrt(lM_cos**2 + width**2)
    cos_alpha = lM_cos / lM
    return lM, cos_alpha, cos_alpha * (vMT - vT)


def rigid_fibre(lMT: Any, vMT: Any, *, lts: Any, width: Any) -> tuple[Any, Any, Any]:
    """Fibre length, cos(alpha) and fibre velocity (m, 1, m/s) with a rigid tendon of length ``lts``."""
    ca = _ca()
    lM = ca.sqrt((lMT - lts) ** 2 + width**2)
    cos_alpha = (lMT - lts) / lM
    return lM, cos_alpha, vMT * cos_alpha


def fibre_force(a: Any, fL: Any, fV: Any, fPE: Any, vM: Any, beta: float) -> Any:
    """Normalised fibre force a f_L f_V + f_PE + beta v~ (along the fibre, in units of F_max)."""
    return a * fL * fV + fPE + beta * vM


def hill_residual(a: Any, fL: Any, fV: Any, fPE: Any, vM: Any, fT: Any, cos_alpha: Any, beta: float) -> Any:
    """The Hill equilibrium a f_L f_V + f_PE + beta v~ - F~T / cos(alpha) (0 when it holds)."""
    return fibre_force(a, fL, fV, fPE, vM, beta) - fT / cos_alpha


def force_velocity_inverse(fV: Any) -> Any:
    """v~ with f_V(v~) = ``fV`` (the force-velocity curve is an affine asinh)."""
    ca = _ca()
    return (ca.sinh((fV - _D4) / _D1) - _D3) / _D2


def solve_fibre_velocity(c: Any, r: Any, beta: float, iterations: int = 6) -> Any:
    """v~ solving c f_V(v~) + beta v~ = r (c = a f_L >= 0, r = F~T / cos(alpha) - f_PE), explicitly.

    The left side increases strictly with v~ (slope >= beta > 0).  Start: the
    inverse force-velocity curve of ``r / c`` kept inside the curve's range on
    v~ in [-1, 1] with a smooth clamp (which also covers c -> 0); then
    ``iterations`` Newton steps on the full equation, unrolled so that the
    solve is one CasADi expression (the forward simulation's compiled code).
    Five steps leave |v~ error| < 1e-13 over v~ in [-1.5, 1.5], a in [0, 1.5];
    the sixth covers states far outside it (tested: residual < 1e-9).  Halley
    steps (3 for the same accuracy in that range) failed on such states.
    """
    ca = _ca()
    lo, hi = force_velocity(-1.0), force_velocity(1.0)
    target = r / (c + 1e-6)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * 0.999
    v = force_velocity_inverse(mid + half * ca.tanh((target - mid) / half))
    for _ in range(iterations):
        v = v - (c * force_velocity(v) + beta * v - r) / (c * force_velocity_slope(v) + beta)
    return v


def activation_rate(e: Any, a: Any, tau_act: float, tau_deact: float, b: float) -> Any:
    """Smooth first-order activation dynamics of De Groote et al. 2016 (eqs. 1-2).

    da/dt = [ f / (tau_act (0.5 + 1.5 a)) + (1 - f) (0.5 + 1.5 a) / tau_deact ] (e - a),
    f = 0.5 + 0.5 tanh(b (e - a)).
    """
    ca = _ca()
    f = 0.5 + 0.5 * ca.tanh(b * (e - a))
    return (f / (tau_act * (0.5 + 1.5 * a)) + (1.0 - f) * (0.5 + 1.5 * a) / tau_deact) * (e - a)
