"""Overlay full cycles written by ``physiology_variant.py`` / ``corridor_diagnostic.py`` on reference data.

    python tests/benchmarks/plot_cycles.py OUT.png REFERENCE.csv LABEL=RUN.npz [LABEL=RUN.npz ...]
        [--quantities knee_angle,grf_vertical] [--model KEY=JSON ...]

Each ``RUN.npz`` is a full gait cycle (``percent`` and the trajectory's cycle
signals).  A quantity is taken from the run through the model's
``reference_maps()`` (coordinate, scale and offset, as the deviation metrics
read it), so the plot uses the same mapping as R^2 and dev; the reference mean
+- 1 SD is shaded.  The runs' model is gait2d at the studies' 62 kg and 1.70 m,
with ``--model`` settings (e.g. ``--model toes=true`` when the runs have the MTP
coordinates).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def run_curve(model, cycle: dict, quantity: str, unit: str) -> np.ndarray:
    """The run's ``quantity`` over its cycle in ``unit`` (the reference's), by the model's map."""
    from paretogait.analysis import _to_reference_units

    m = model.reference_maps()[quantity]
    labels = model.signals()[m.signal].labels
    row = np.asarray(cycle[m.signal], dtype=float)[list(labels).index(m.channel)]
    return _to_reference_units(row, m, unit)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("reference", type=Path)
    ap.add_argument("runs", nargs="+", help="LABEL=RUN.npz")
    ap.add_argument("--quantities", default="hip_flexion,knee_angle,ankle_angle,grf_vertical")
    ap.add_argument("--model", action="append", default=[])
    args = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from paretogait_plugins.models.gait2d.model import Gait2D

    from paretogait.reference import load_reference

    settings = {k: json.loads(v) for k, v in (s.split("=", 1) for s in args.model)}
    model = Gait2D(body_mass=62.0, height=1.70, **settings)
    ref = load_reference(args.reference, extra_units={q: m.unit for q, m in model.reference_maps().items()})
    qs = args.quantities.split(",")
    fig, axes = plt.subplots(1, len(qs), figsize=(4.2 * len(qs), 3.4), squeeze=False)
    for ax, q in zip(axes[0], qs):
        c = ref.get(q)
        p = np.asarray(c.percent, dtype=float)
        mean = np.asarray(c.mean, dtype=float)
        ax.plot(p, mean, "k-", lw=1.2, label=f"{args.reference.stem} mean")
        if c.sd is not None:
            sd = np.asarray(c.sd, dtype=float)
            ax.fill_between(p, mean - sd, mean + sd, color="0.85", label="± 1 SD")
        for spec in args.runs:
            label, path = spec.split("=", 1)
            d = np.load(path)
            ax.plot(d["percent"], run_curve(model, dict(d), q, c.unit), lw=1.4, label=label)
        ax.set_title(f"{q} ({c.unit})")
        ax.set_xlabel("% gait cycle")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
