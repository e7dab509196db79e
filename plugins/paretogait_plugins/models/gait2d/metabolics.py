"""Smooth muscle energetics: Bhargava et al. (2004), as smoothed by Falisse et al. (2019).

Bhargava LJ, Pandy MG, Anderson FC (2004). A phenomenological model for
estimating metabolic energy consumption in muscle contraction. J Biomech
37:81-88.  The smooth approximation (tanh switches, total heat rate kept
>= 1 W/kg, no negative mechanical work) follows Falisse et al. 2019
(``getMetabolicEnergySmooth2004all``); the maintenance heat is scaled by the
normalised fibre length, as there.  Per muscle, in W:

    Adot = m_mus (40 f_st u_st + 133 (1 - f_st) u_ft)
    Mdot = m_mus l~ (74 f_st u_st + 111 (1 - f_st) u_ft)
    Sdot = -alpha v_M,  alpha = 0.16 a f_L F_max + 0.18 F_fib (shortening), 0.157 F_fib (lengthening)
    Wdot = -F_ce v_M while shortening

with ``u_st = sin(pi e / 2)``, ``u_ft = 1 - cos(pi e / 2)``, ``F_ce`` the
active fibre force and ``F_fib`` the total fibre force.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["bhargava2004"]


def bhargava2004(
    e: Any,
    a: Any,
    lM: Any,
    vM: Any,
    F_ce: Any,
    F_pass: Any,
    f_L: Any,
    F_max: Any,
    mass: Any,
    slow_twitch: Any,
    b: float,
) -> tuple[Any, Any, Any, Any, Any]:
    """Metabolic rate per muscle ``(edot, Adot, Mdot, Sdot, Wdot)`` in W (vectors)."""
    import casadi as ca

    ft = 1.0 - slow_twitch
    u_st = slow_twitch * ca.sin(0.5 * math.pi * e)
    u_ft = ft * (1.0 - ca.cos(0.5 * math.pi * e))
    Adot = mass * (40.0 * u_st + 133.0 * u_ft)
    Mdot = mass * lM * (74.0 * u_st + 111.0 * u_ft)
    F_iso = a * f_L * F_max
    F_fib = F_ce + F_pass
    lengthening = 0.5 + 0.5 * ca.tanh(b * vM)
    shortening = 1.0 - lengthening
    alpha = (0.16 * F_iso + 0.18 * F_fib) * shortening + 0.157 * F_fib * lengthening
    Sdot = -alpha * vM
    Wdot = -F_ce * vM * shortening
    # total rate non-negative: raise the shortening heat where needed
    total = Adot + Mdot + Sdot + Wdot
    Sdot = Sdot - total * (0.5 + 0.5 * ca.tanh(-b * total))
    # total heat rate at least 1 W/kg of muscle
    heat = (Adot + Mdot + Sdot) / mass
    heat = heat + (1.0 - heat) * (0.5 + 0.5 * ca.tanh(b * (1.0 - heat)))
    edot = heat * mass + Wdot
    return edot, Adot, Mdot, Sdot, Wdot
