"""Twin experiments: a reference predicted by the project itself at known weights.

A twin experiment tests the upper level where the answer is known: the
lower level predicts a gait at hidden weights ``w*``; that prediction,
written as a tidy reference CSV, is the "experimental" data of a second
study, whose search must recover ``w*`` (or show that the deviation is flat
around it: then ``w*`` is not identifiable from these quantities).

:func:`twin_csv` turns one stored evaluation into such a CSV
(``quantity,unit,percent_gait_cycle,mean,sd``):

* ``mean``: the evaluation's stored full-cycle signal of each quantity, mapped
  back from model units into the quantity's unit through the model's
  :class:`~paretogait.interfaces.ReferenceMap` (the inverse of what
  ``rms_sd`` applies, found from the same ``model_curves`` map: no second
  copy of the unit conversions);
* ``sd`` (**the SD rule**): the SD of the same quantity in a real reference
  (``sd_from``, e.g. Falisse et al. 2019), interpolated onto the
  prediction's percent grid, so that the twin's deviations are in the same
  SD units as the real study's; where that SD is below ``SD_FLOOR`` (0.1)
  times its RMS over the cycle (e.g. the vertical GRF in swing, SD 0), the
  floor is used, since a prediction is never exactly 0 there.

Command line (the one that produced ``data/references/twin_walking.csv``)::

    python -m paretogait.twin STUDY.h5 --eval-id N --sd-from REF.csv --out OUT.csv \\
        hip_flexion knee_angle ankle_angle grf_vertical grf_ap hip_moment ...
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from paretogait.errors import InputError, ParetogaitError

__all__ = ["SD_FLOOR", "interpolate_tidy", "main", "twin_csv"]

#: The twin's SD is at least this fraction of the real SD's RMS over the cycle.
SD_FLOOR = 0.1


def _affine(model, quantity: str, unit: str) -> tuple[float, float, str, str]:
    """``model_value = a * reference_value + b`` for ``quantity`` in ``unit``."""
    from paretogait.reference import Reference, ReferenceCurve, model_curves

    probe = Reference({quantity: ReferenceCurve(quantity, unit, np.array([0.0, 50.0]),
                                                np.array([0.0, 1.0]), np.array([1.0, 1.0]))})
    sig, ch, mean, _ = model_curves(probe, model)[quantity]
    return float(mean[1] - mean[0]), float(mean[0]), sig, ch


def twin_csv(study: str | Path, eval_id: int, quantities: Sequence[str], *,
             sd_from: str | Path, digits: int = 9) -> str:
    """The text of a tidy CSV: evaluation ``eval_id``'s predicted ``quantities`` with SDs."""
    from paretogait import registry
    from paretogait.config import parse_study
    from paretogait.reference import load_reference
    from paretogait.storage import StudyStore

    with StudyStore.open(study, "r") as store:
        traj = store.read_trajectory(int(eval_id))
        text = str(store.attrs.get("study_text", ""))
    if traj is None or traj.percent is None:
        raise InputError(f"{study}: evaluation {eval_id} has no stored full-cycle trajectory")
    spec = parse_study(text, source=str(study))
    model = registry.create("models", spec.model.name, spec.model.params, where="model")
    model.plugin_name = spec.model.name
    real = load_reference(Path(sd_from), extra_units={q: m.unit for q, m in
                                                      model.reference_maps().items()})
    missing = [q for q in quantities if q not in real]
    if missing:
        raise InputError(f"{sd_from} has no SD for {', '.join(missing)}")
    percent = np.asarray(traj.percent, dtype=float)
    grid = percent[percent < 100.0] if percent[-1] >= 100.0 else percent
    sds = real.select(quantities).resample(grid)
    lines = ["quantity,unit,percent_gait_cycle,mean,sd"]
    for q in quantities:
        unit = real.get(q).unit
        a, b, sig, ch = _affine(model, q, unit)
        sim = np.asarray(traj.channel(sig, ch, cycle=True), dtype=float)[: len(grid)]
        values = (sim - b) / a
        sd = np.asarray(sds.get(q).sd, dtype=float)
        sd = np.maximum(sd, SD_FLOOR * float(np.sqrt(np.mean(np.square(sd)))))
        for p, v, s in zip(grid, values, sd):
            lines.append(f"{q},{unit},{p:g},{float(f'{v:.{digits}g}') + 0.0:.{digits}g},"
                         f"{s:.{digits}g}")
    return "\n".join(lines) + "\n"


def interpolate_tidy(a: str | Path, speed_a: float, b: str | Path, speed_b: float,
                     speed: float, *, digits: int = 6) -> str:
    """A tidy CSV at ``speed`` interpolated linearly in speed between two tidy CSVs.

    Both files must list the same quantities, units and percent grids (the
    Hamner 2013 files do); mean and SD are each interpolated,
    ``x = (1 - t) x_a + t x_b`` with ``t = (speed - speed_a) / (speed_b -
    speed_a)``.  Used for ``data/references/tidy_hamner2013_3.5ms_interpolated.csv``.
    """
    import csv

    if not speed_a < speed <= speed_b:
        raise InputError(f"speed {speed} must lie in ({speed_a}, {speed_b}]")
    t = (speed - speed_a) / (speed_b - speed_a)

    def rows(path: str | Path) -> list[list[str]]:
        with open(path, newline="", encoding="utf-8") as fh:
            return list(csv.reader(fh))

    ra, rb = rows(a), rows(b)
    if ra[0] != rb[0] or len(ra) != len(rb) or [r[:3] for r in ra] != [r[:3] for r in rb]:
        raise InputError(f"{a} and {b} do not list the same quantities, units and percents")
    i_mean, i_sd = ra[0].index("mean"), ra[0].index("sd")
    out = [",".join(ra[0])]
    for x, y in zip(ra[1:], rb[1:]):
        row = list(x)
        for i in (i_mean, i_sd):
            v = (1 - t) * float(x[i]) + t * float(y[i])
            row[i] = f"{float(f'{v:.{digits}g}') + 0.0:.{digits}g}"
        out.append(",".join(row))
    return "\n".join(out) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m paretogait.twin", description=__doc__.split("\n")[0])
    ap.add_argument("study", type=Path)
    ap.add_argument("quantities", nargs="+")
    ap.add_argument("--eval-id", type=int, required=True)
    ap.add_argument("--sd-from", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    try:
        if args.out.exists():
            raise InputError(f"{args.out} already exists; not overwriting it")
        text = twin_csv(args.study, args.eval_id, args.quantities, sd_from=args.sd_from)
    except ParetogaitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.write_text(text, encoding="utf-8")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
