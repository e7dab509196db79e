"""Metabolic energy rate, seed 000 objective (iv).

Formula (integral, per distance; seed 000 eq. 1, fourth entry
``||Edot_m||_2^2``)::

    aggregate="per_muscle" (default):  J = (1/d) * integral_0^T sum_i |Edot_i(t)|^p dt
    aggregate="total":                 J = (1/d) * integral_0^T |sum_i Edot_i(t)|^p dt

``Edot`` the metabolic energy rates of the muscles (signal ``edot``, W),
``p = exponent`` (default 2), ``d`` the distance travelled by the pelvis,
``T`` half a gait cycle.  Unit: ``W^2 s/m`` for ``p = 2``.

Why ``per_muscle`` is the default: the seed writes the norm of the vector
``Edot_m`` (subscript ``m``: one entry per muscle), and ``||x||_2^2`` of a
vector is the sum of its squared entries.  The framework the seed uses
(Falisse et al. 2019, J R Soc Interface 16:20190402, eq. 2.1 ``|Edot|^2``)
does the same in its published code: the per-muscle rates raised to the
exponent ``exp_E = 2``, summed, divided by the number of muscles and by the
body mass.  Those two constant factors cancel in the utopia/nadir
normalisation and are left out.  Squaring per muscle spreads the metabolic
load over muscles; ``"total"`` squares the whole-body rate instead (a
different optimum), offered for comparison.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

import casadi as ca

from paretogait.interfaces import Objective
from paretogait_plugins.objectives.muscle_effort import Exponent, power_sum

__all__ = ["MetabolicRate"]


class MetabolicRate(Objective):
    """``(1/d) * integral of sum_i Edot_i^2 dt`` (or ``(sum_i Edot_i)^2``), in W^2 s/m.

    Example
    -------
    >>> from paretogait.records import Trajectory
    >>> traj = Trajectory(time=[0.0, 1.0], distance=1.0,
    ...                   signals={"edot": [[30.0, 30.0], [40.0, 40.0]]})
    >>> MetabolicRate().evaluate(traj), MetabolicRate(aggregate="total").evaluate(traj)
    (2500.0, 4900.0)
    """

    kind = "integral"
    plugin_name = "metabolic_rate"
    signals = ("edot",)
    unit = "W^2 s/m"

    def __init__(
        self,
        *,
        aggregate: Literal["per_muscle", "total"] = "per_muscle",
        exponent: Exponent = 2.0,
    ) -> None:
        self.aggregate = aggregate
        self.exponent = exponent

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        edot = s["edot"]
        if self.aggregate == "total":
            edot = ca.sum1(edot)
        return power_sum(edot, self.exponent)
