"""Arm activations, seed 000 objective (ii).

Formula (integral, per distance; seed 000 eq. 1, second entry)::

    J = (1/d) * integral_0^T ||a_arms(t)||_2^2 dt = (1/d) * integral_0^T sum_j a_arms,j(t)^2 dt

``a_arms`` the activations of the arm actuators (signal ``a_arms``,
dimensionless), ``d`` the distance travelled by the pelvis, ``T`` half a gait
cycle.  Unit: ``s/m``.  Falisse et al. 2019 (eq. 2.1) penalise the arm
*excitations* ``|e_arms|^2`` instead; with their first-order arm activation
dynamics the two differ little, and the seed names activations.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca

from paretogait.interfaces import Objective

__all__ = ["ArmActivation"]


class ArmActivation(Objective):
    """``(1/d) * integral of sum_j a_arms,j^2 dt`` (seed 000 eq. 1, objective ii)."""

    kind = "integral"
    plugin_name = "arm_activation"
    signals = ("a_arms",)
    unit = "s/m"

    def __init__(self) -> None:
        pass

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        return ca.sumsqr(s["a_arms"])
