"""Metabolic cost of transport.

Formula (integral, per distance)::

    CoT = 1/(m d) * integral_0^T sum_i Edot_i(t) dt

``Edot`` the metabolic energy rates of the muscles (signal ``edot``, W),
``m`` the body mass (kg), ``d`` the distance travelled by the pelvis over
``[0, T]``.  Unit: ``J/(kg m)`` -- metabolic energy per kilogram of body mass
per metre walked.  Over a symmetric half cycle it equals the full-cycle value
(both energy and distance halve).

Source: the cost of transport that Falisse et al. 2019 (J R Soc Interface
16:20190402) report for their predicted walking, 3.55 J/kg/m against
3.35 +- 0.25 J/kg/m measured; a result of this objective is directly
comparable with those numbers.  Sanity check in the same unit: 270 W of
whole-body metabolic rate for a 62 kg subject at 1.3 m/s is
270 / (62 * 1.3) = 3.35 J/kg/m.  ``Edot`` is summed as given (negative
per-muscle rates, if the metabolic model allows them, reduce the sum), and no
basal rate is added: add it to the model's ``edot`` if wanted.

Body mass: ``body_mass`` (kg) when given; otherwise ``check_model(model)``
takes it from the model's ``body_mass`` (a float attribute or property in kg,
or a method returning one).  Evaluating with neither is an
:class:`~paretogait.errors.InputError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Annotated, Any

import casadi as ca
from pydantic import Field

from paretogait.errors import InputError
from paretogait.interfaces import Model, Objective

__all__ = ["CostOfTransport"]


def _check_mass(owner: str, value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(
            f"The 'body_mass' {where} of {owner} must be a number in kg; got {value!r}"
        )
    if not (0 < value < math.inf):
        raise InputError(f"The 'body_mass' {where} of {owner} must be > 0 (kg); got {value}")
    return float(value)


class CostOfTransport(Objective):
    """``1/(m d) * integral of sum_i Edot_i dt``, in J/(kg m).

    Example
    -------
    >>> from paretogait.records import Trajectory
    >>> traj = Trajectory(time=[0.0, 0.5], distance=0.65,       # 1.3 m/s
    ...                   signals={"edot": [[200.0, 200.0], [70.0, 70.0]]})
    >>> round(CostOfTransport(body_mass=62.0).evaluate(traj), 2)
    3.35
    """

    kind = "integral"
    plugin_name = "cost_of_transport"
    signals = ("edot",)
    unit = "J/(kg m)"

    def __init__(self, *, body_mass: Annotated[float, Field(gt=0)] | None = None) -> None:
        self.body_mass = body_mass

    @classmethod
    def example_params(cls) -> dict[str, float]:
        return {"body_mass": 75.0}

    def mass(self) -> float:
        """The body mass used (kg): ``body_mass``, else the one bound from the model."""
        if self.body_mass is not None:
            return float(self.body_mass)
        bound = getattr(self, "body_mass_", None)
        if bound is None:
            raise InputError(
                f"objective {self.plugin_name!r} needs the body mass: pass body_mass=... (kg) or "
                f"call check_model(model) with a model that has a body_mass"
            )
        return bound

    def bind(self, model: Model) -> None:
        """Take the body mass from ``model.body_mass`` (only used when ``body_mass`` is None)."""
        value = getattr(model, "body_mass", None)
        if callable(value):
            value = value()
        if value is None:
            if self.body_mass is None:
                raise InputError(
                    f"objective {self.plugin_name!r}: model {model.plugin_name!r} has no "
                    f"body_mass; pass body_mass=... (kg) to the objective"
                )
            return
        self.body_mass_ = _check_mass(self.plugin_name, value, "of the model")

    def check_model(self, model: Model) -> None:
        super().check_model(model)
        self.bind(model)

    def _integrand(self, s: Mapping[str, Any]) -> Any:
        return ca.sum1(s["edot"]) / self.mass()

    def __getstate__(self) -> dict[str, Any]:
        state = super().__getstate__()
        if "body_mass_" in self.__dict__:
            state["body_mass_"] = self.body_mass_  # a plain float; no model in the worker
        return state
