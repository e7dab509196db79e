"""Soft maximum of muscle activations (muscle fatigue), seed 000 objective (i).

Formula (integral, per distance; seed 000 eq. 1, first entry)::

    J = (1/d) * integral_0^T  ||a_m(t)||_p^p dt = (1/d) * integral_0^T sum_i a_i(t)^p dt

with ``p = exponent = 100``: the ``p``-norm tends to the largest activation as
``p`` grows, so the criterion penalises the most active muscle, "representative
of muscle fatigue" (seed 000).  ``a`` the muscle activations (signal ``a``),
``d`` the distance travelled by the pelvis, ``T`` half a gait cycle.
Unit: ``s/m``.

Numbers: with ``p = 100`` the values are tiny (``0.5**100 ~ 8e-31``,
``0.9**100 ~ 2.7e-5``); that is expected, and the utopia/nadir normalisation
of the study brings the objective to [0, 1].  For an even integer ``p`` the
integrand is ``a**p`` (smooth); otherwise ``|a|**p``.
"""

from __future__ import annotations

from paretogait_plugins.objectives.muscle_effort import Exponent, MuscleEffort

__all__ = ["SoftMaxActivation"]


class SoftMaxActivation(MuscleEffort):
    """``(1/d) * integral of sum_i a_i^100 dt`` (seed 000 eq. 1, objective i).

    The same computation as :class:`MuscleEffort`, with the seed's exponent as
    default; ``muscles`` restricts it to named muscles (bound as there).

    Example
    -------
    >>> import numpy as np
    >>> from paretogait.records import Trajectory
    >>> traj = Trajectory(time=[0.0, 0.5], distance=0.5, signals={"a": [[0.9, 0.9], [0.1, 0.1]]})
    >>> f"{SoftMaxActivation().evaluate(traj):.4e}"     # 0.9**100 + 0.1**100
    '2.6561e-05'
    """

    plugin_name = "soft_max_activation"

    def __init__(self, *, exponent: Exponent = 100.0, muscles: list[str] | None = None) -> None:
        self.exponent = exponent
        self.muscles = muscles
