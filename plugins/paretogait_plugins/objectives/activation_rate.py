"""Rate of change of muscle activations (smoothness), seed 000 objective (iii).

Formula (integral, per distance; seed 000 eq. 1, third entry)::

    J = (1/d) * integral_0^T ||adot_m(t)||_2^2 dt = (1/d) * integral_0^T sum_i adot_i(t)^2 dt

``adot`` the time derivatives of the muscle activations (signal ``adot``,
1/s), ``d`` the distance travelled by the pelvis, ``T`` half a gait cycle.
Unit: ``1/(s m)`` (``(1/s)^2 * s / m``).  The seed's eq. 1 prints the third
entry as ``||a_m||_2^2``; its text names it "time-derivative of muscle
activations for smoothness", which is what this objective computes (with
implicit activation dynamics ``adot`` is a control of the collocation).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca

from paretogait.interfaces import Objective

__all__ = ["ActivationRate"]


class ActivationRate(Objective):
    """``(1/d) * integral of sum_i adot_i^2 dt`` (seed 000 eq. 1, objective iii)."""

    kind = "integral"
    plugin_name = "activation_rate"
    signals = ("adot",)
    unit = "1/(s m)"

    def __init__(self) -> None:
        pass

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        return ca.sumsqr(s["adot"])
