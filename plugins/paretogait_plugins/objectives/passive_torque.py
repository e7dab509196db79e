"""Passive joint torques.

Formula (integral, per distance; Falisse et al. 2019, J R Soc Interface
16:20190402, eq. 2.1, term ``w4 |T_passive|^2``)::

    J = (1/d) * integral_0^T sum_k tau_passive,k(t)^2 dt

``tau_passive`` the passive joint torques (signal ``tau_passive``, N m: the
torques of the passive elastic/damping elements that model ligaments and
joint limits), ``d`` the distance travelled by the pelvis.  Penalising them
keeps the predicted joints away from their range limits.
Unit: ``N^2 m s`` (``(N m)^2 * s / m``).

Which coordinates: by default all of them.  ``exclude`` drops coordinates by
label (as the model names its ``tau_passive`` channels), e.g. joints whose
passive torque is an elastic element of the model rather than a range limit.
Falisse et al.'s code penalises the range-limit moments only; the linear
spring of their MTP joint (25 N m/rad, 0.4 N m s/rad) is computed separately
and stays out of the term.  gait2d's toes have one ``tau_passive`` channel per
MTP joint holding that spring, its damper and the range limit together, so
``exclude = ["mtp_angle_r", "mtp_angle_l"]`` leaves the spring out (and the MTP
limit with it).  Labels are bound as in
:class:`~paretogait_plugins.objectives.muscle_effort.ChannelSelection`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca

from paretogait.interfaces import Objective
from paretogait_plugins.objectives.muscle_effort import ChannelSelection

__all__ = ["PassiveTorque"]


class PassiveTorque(ChannelSelection, Objective):
    """``(1/d) * integral of sum_k tau_passive,k^2 dt`` (Falisse 2019 eq. 2.1), optionally without some coordinates."""

    kind = "integral"
    plugin_name = "passive_torque"
    signals = ("tau_passive",)
    unit = "N^2 m s"
    selection_signal = "tau_passive"
    selection_what = "coordinates"

    def __init__(self, *, exclude: list[str] | None = None) -> None:
        self.exclude = exclude

    def _exclude(self) -> Sequence[str] | None:
        return self.exclude

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        return ca.sumsqr(self._select(s["tau_passive"]))
