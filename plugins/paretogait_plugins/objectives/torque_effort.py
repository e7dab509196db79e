"""Effort of the ideal torque actuators.

Formula (integral, per distance)::

    J = (1/d) * integral_0^T sum_k a_torque,k(t)^2 dt

``a_torque`` the activations of the model's torque actuators (signal
``a_torque``, dimensionless: torque over the actuator's optimal torque), ``d``
the distance travelled by the pelvis.  Unit: ``s/m``.

Source: the squared-control effort of OpenSim Moco's ``MocoControlGoal``
(exponent 2, divided by displacement as in example2DWalking) applied to the
torque actuators only; Falisse et al. 2019 (eq. 2.1) use the same form for
their arm actuators (``|e_arms|^2``), which here is
:class:`~paretogait_plugins.objectives.arm_activation.ArmActivation`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca

from paretogait.interfaces import Objective

__all__ = ["TorqueEffort"]


class TorqueEffort(Objective):
    """``(1/d) * integral of sum_k a_torque,k^2 dt``."""

    kind = "integral"
    plugin_name = "torque_effort"
    signals = ("a_torque",)
    unit = "s/m"

    def __init__(self) -> None:
        pass

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        return ca.sumsqr(s["a_torque"])
