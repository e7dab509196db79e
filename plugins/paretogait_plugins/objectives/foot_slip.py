"""Work done by the foot-ground friction: how much the feet slide under load.

Formula (integral, per distance)::

    J = (1/d) * integral_0^T P_slip(t) dt

``P_slip`` the power the foot-ground friction dissipates (signal
``slip_power``, W: for every contact sphere, minus its friction force times
the slip velocity of its contact point, summed over both feet), ``d`` the
distance travelled by the pelvis.  Unit: ``J/m``.

Why: a smooth contact law lets a predicted foot land skidding.  On gait2d's
collocation walking the heel touches down moving forward at 1.9-3.0 m/s and
slides 2-6 cm while the friction brakes it with 1.0-2.4 times the vertical
force (docs/physiology.md, "The landing skid"), where a human landing uses at
most 0.17 of it (the Falisse 2019 reference) and a shoe-floor friction of 0.47
prevents slips at heel strike (Yamaguchi & Hokkirigawa 2008, Ind Health
46:23-31).  The ground then takes the swing leg's momentum, free of cost,
that a human's hamstrings take in terminal swing.  Penalising the friction
work makes sliding cost what it does not cost the model otherwise.  A project
criterion (no published predictive simulation penalises it that we know of);
weight it as any other objective.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca

from paretogait.interfaces import Objective

__all__ = ["FootSlip"]


class FootSlip(Objective):
    """``(1/d) * integral of slip_power dt``, in J/m.

    Example
    -------
    >>> from paretogait.records import Trajectory
    >>> traj = Trajectory(time=[0.0, 0.5], distance=0.65, signals={"slip_power": [[2.6, 2.6]]})
    >>> round(FootSlip().evaluate(traj), 2)
    2.0
    """

    kind = "integral"
    plugin_name = "foot_slip"
    signals = ("slip_power",)
    unit = "J/m"

    def __init__(self) -> None:
        pass

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        return ca.sum1(s["slip_power"])
