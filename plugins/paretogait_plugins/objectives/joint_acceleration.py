"""Joint accelerations.

Formula (integral, per distance; Falisse et al. 2019, J R Soc Interface
16:20190402, eq. 2.1, term ``w3 |qddot|^2``)::

    J = (1/d) * integral_0^T sum_{k in K} qddot_k(t)^2 dt

``qddot`` the generalised accelerations (signal ``qddot``: rad/s^2 for
rotations, m/s^2 for the pelvis translations), ``K`` every coordinate except
the ones named in ``exclude``, ``d`` the distance travelled by the pelvis.
Unit: ``1/(s^3 m)`` with rotations in rad (``(1/s^2)^2 * s / m``); mixing in
translations adds ``m^2`` terms of a different unit, hence the option.

Which coordinates: by default all of them, as eq. 2.1 writes ``|qddot|^2``.
(Falisse's published code sums the accelerations of every coordinate except
the arms, pelvis translations included; the arms are covered by their own
effort term.)  To penalise rotations only, name the pelvis translations, e.g.
``exclude = ["pelvis_tx", "pelvis_ty"]`` (labels as the model names its ``q``
channels).  The labels are bound as in
:class:`~paretogait_plugins.objectives.muscle_effort.ChannelSelection`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca

from paretogait.interfaces import Objective
from paretogait_plugins.objectives.muscle_effort import ChannelSelection

__all__ = ["JointAcceleration"]


class JointAcceleration(ChannelSelection, Objective):
    """``(1/d) * integral of sum_k qddot_k^2 dt``, optionally without some coordinates."""

    kind = "integral"
    plugin_name = "joint_acceleration"
    signals = ("qddot",)
    unit = "1/(s^3 m)"
    selection_signal = "qddot"
    selection_what = "coordinates"

    def __init__(self, *, exclude: list[str] | None = None) -> None:
        self.exclude = exclude

    def _exclude(self) -> Sequence[str] | None:
        return self.exclude

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        return ca.sumsqr(self._select(s["qddot"]))
