"""Passive joint torques.

Formula (integral, per distance; Falisse et al. 2019, J R Soc Interface
16:20190402, eq. 2.1, term ``w4 |T_passive|^2``)::

    J = (1/d) * integral_0^T sum_k tau_passive,k(t)^2 dt

``tau_passive`` the passive joint torques (signal ``tau_passive``, N m: the
torques of the passive elastic/damping elements that model ligaments and
joint limits), ``d`` the distance travelled by the pelvis.  Penalising them
keeps the predicted joints away from their range limits.
Unit: ``N^2 m s`` (``(N m)^2 * s / m``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca

from paretogait.interfaces import Objective

__all__ = ["PassiveTorque"]


class PassiveTorque(Objective):
    """``(1/d) * integral of sum_k tau_passive,k^2 dt`` (Falisse 2019 eq. 2.1)."""

    kind = "integral"
    plugin_name = "passive_torque"
    signals = ("tau_passive",)
    unit = "N^2 m s"

    def __init__(self) -> None:
        pass

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        return ca.sumsqr(s["tau_passive"])
