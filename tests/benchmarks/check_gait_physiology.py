"""Does the predicted gait look like human gait?  (issue 4, "what must hold")

Prints every figure of the walking and running criteria (see
``paretogait_plugins.solvers.collocation.physiology``) for the solves that
``tests/solvers/test_gait_physiology.py`` asserts: the solver settings,
model, objectives and reference of ``studies/walking_collocation.toml`` and
``studies/running_collocation.toml``, equal weights, weighted Chebyshev, the
fixed anchors of that test.  Exits 1 when a criterion fails.

Run: ``taskset -c 1 env OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python tests/benchmarks/check_gait_physiology.py``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "solvers"))

from test_gait_physiology import NADIR, RUN_NADIR, RUN_UTOPIA, UTOPIA, solve_study  # noqa: E402

from paretogait_plugins.solvers.collocation.physiology import (  # noqa: E402
    gait_figures,
    running_checks,
    walking_checks,
)


def main() -> int:
    ok_all = True
    for study, checks, norm in (("walking_collocation.toml", walking_checks, (UTOPIA, NADIR)),
                                ("running_collocation.toml", running_checks, (RUN_UTOPIA, RUN_NADIR))):
        t0 = time.perf_counter()
        model, res = solve_study(study, *norm)
        wall = time.perf_counter() - t0
        print(f"{study}: {res.state} {res.status}, {res.iterations} iterations, "
              f"{wall:.1f} s (IPOPT {res.info.get('t_solver', float('nan')):.1f} s)")
        if res.state != "COMPLETE":
            ok_all = False
            continue
        g = gait_figures(model, res.trajectory)
        print("  half cycle %.3f s; GRF peaks %s BW at %s %%; stance %.3f; flight %.2f; "
              "swing knee flexion %.1f deg; deepest sphere %.2f cm" % (
                  res.info["half_cycle_duration"], [round(p, 3) for p in g["peaks_bw"]],
                  g["peak_percent"], g["stance_fraction"], g["flight_fraction"],
                  g["knee_swing_flexion_deg"], 100 * g["max_penetration"]))
        for what, ok, value in checks(g):
            print(f"  {'ok  ' if ok else 'FAIL'} {what}: {value}")
            ok_all &= ok
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
