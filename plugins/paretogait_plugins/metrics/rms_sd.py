"""``rms_sd``: RMS error normalised by the experimental SD (seed 000, equation 5)."""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from pydantic import AfterValidator, Field

from paretogait.errors import InputError, ReferenceError_
from paretogait.interfaces import Metric, Model
from paretogait.records import Trajectory
from paretogait.reference import Reference, model_curves

__all__ = ["RmsSd"]


def _unique(names: list[str]) -> list[str]:
    if len(set(names)) != len(names):
        raise ValueError(f"lists a name twice: {names}")
    return names


#: Reference quantity names: at least one, none twice.
Quantities = Annotated[list[str], Field(min_length=1), AfterValidator(_unique)]


class RmsSd(Metric):
    """Mean over quantities of ``rms(mean_exp - sim) / rms(sd_exp)``.

    This is one deviation term of seed 000, equation 5 (``dev_ja`` with the
    joint angles as ``quantities``, ``dev_grf`` with the GRFs, ``dev_tq``
    with the joint moments)::

        dev = (1 / N) * sum_q  rms(m_q - s_q) / rms(sd_q),   rms(x) = sqrt(mean_k x_k**2)

    computed as follows, for each of the ``N`` quantities ``q``:

    1. the reference curve of ``q`` (mean and SD) is linearly interpolated
       onto the trajectory's percent grid ``trajectory.percent`` (periodic:
       0 % and 100 % are the same instant; see ``ReferenceCurve.resample``);
    2. it is mapped into model units by the model's ``ReferenceMap``
       (``m = scale * mean + offset``, ``sd_q = |scale| * sd``, after unit
       conversion), which also names the model signal and channel;
    3. ``s_q = trajectory.channel(signal, channel, cycle=True)``, the
       simulated full cycle on the same grid;
    4. both RMS values are plain means over the grid points (unweighted;
       a grid holding both 0 % and 100 % counts that instant twice).

    Because the SD is mapped with the same ``|scale|`` and unit factor as
    the mean, the ratio does not depend on the units.  ``sim = mean + k*sd``
    gives ``|k|`` for every quantity.  Errors: a quantity missing from the
    reference or the trajectory, a reference without SD (OpenSim files), an
    SD that is zero over the whole grid, non-finite simulated values.

    Parameters
    ----------
    quantities:
        Reference quantities forming this term, e.g.
        ``["hip_flexion", "knee_angle", "ankle_angle"]``.
    """

    def __init__(self, *, quantities: Quantities) -> None:
        self.quantities = quantities

    @classmethod
    def example_params(cls) -> dict[str, list[str]]:
        return {"quantities": ["hip_flexion", "knee_angle", "ankle_angle"]}

    def check_reference(self, reference: Reference, model: Model) -> None:
        """Check, before any solve, that ``reference`` has every quantity with an SD
        and that ``model`` maps each onto one of its signals (errors name both)."""
        model_curves(self._with_sd(reference), model)

    def _with_sd(self, reference: Reference) -> Reference:
        """The metric's quantities of ``reference``; each must have an SD."""
        names = list(self.quantities)
        ref = reference.select(names)
        no_sd = [q for q in names if not ref.get(q).has_sd]
        if no_sd:
            raise ReferenceError_(
                f"metric rms_sd needs the SD of {', '.join(no_sd)}, but reference "
                f"{reference.source} has none (OpenSim .sto/.mot files hold means only; use a "
                f"tidy CSV with an sd column)"
            )
        return ref

    def _evaluate(self, trajectory: Trajectory, reference: Any, model: Model) -> float:
        figures = self._figures(trajectory, reference, model)
        return float(np.mean([f["term"] for f in figures.values()]))

    def _report(self, trajectory: Trajectory, reference: Any,
                model: Model) -> dict[str, dict[str, float]]:
        return self._figures(trajectory, reference, model)

    def _figures(self, trajectory: Trajectory, reference: Any,
                 model: Model) -> dict[str, dict[str, float]]:
        """Per quantity: ``term``, ``r2``, ``rmse`` (reference unit), ``rmse_sd`` (SD units)."""
        names = list(self.quantities)
        if not isinstance(reference, Reference):
            raise InputError(
                "metric rms_sd needs a paretogait.reference.Reference; got "
                f"{type(reference).__name__}"
            )
        if trajectory.percent is None:
            raise InputError(
                "metric rms_sd needs the trajectory's full cycle (trajectory.percent and .cycle); "
                "it has none"
            )
        ref = self._with_sd(reference)
        resampled = ref.resample(trajectory.percent)
        curves = model_curves(resampled, model)
        out: dict[str, dict[str, float]] = {}
        for q in names:
            signal, channel, mean, sd = curves[q]
            try:
                sim = trajectory.channel(signal, channel, cycle=True)
            except KeyError as exc:
                raise InputError(
                    f"metric rms_sd: the trajectory lacks quantity {q!r} (model signal "
                    f"{signal!r}, channel {channel!r}): {exc.args[0]}"
                ) from None
            if not np.all(np.isfinite(sim)):
                raise InputError(f"metric rms_sd: the simulated {q!r} has non-finite values")
            rms_sd = float(np.sqrt(np.mean(np.square(sd))))
            if not rms_sd > 0:
                raise ReferenceError_(
                    f"metric rms_sd: the SD of {q!r} is zero over the whole grid; cannot normalise"
                )
            err = mean - sim
            rmse_model = float(np.sqrt(np.mean(np.square(err))))
            # the reference's own SD, in its own unit: rms(sd_ref) / rms(sd_model)
            # is the unit conversion (mapping scales mean and SD alike)
            sd_ref = np.asarray(resampled.get(q).sd, dtype=float)
            to_ref = float(np.sqrt(np.mean(np.square(sd_ref)))) / rms_sd
            ss_tot = float(np.sum(np.square(mean - mean.mean())))
            pos = sd > 0
            out[q] = {
                "term": rmse_model / rms_sd,
                "r2": 1.0 - float(np.sum(np.square(err))) / ss_tot if ss_tot > 0 else float("nan"),
                "rmse": rmse_model * to_ref,
                "rmse_sd": float(np.sqrt(np.mean(np.square(err[pos] / sd[pos])))),
            }
        return out
