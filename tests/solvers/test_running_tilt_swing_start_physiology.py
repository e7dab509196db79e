"""Issue 12's running criteria of ``studies/running_toes_compliant_falisse_sole_tilt_swing_start.toml``'s prediction.

That study is ``running_toes_compliant_falisse_sole_swing_start.toml`` with Falisse et al.
2019's pelvis-tilt bounds from its reference (the extremes of Hamner 3 m/s's mean pelvis tilt
widened by twice their range: [-16.33, 7.97] deg), every solve started from a stored solution of
this bounded problem, ``data/solutions/running_toes_compliant_falisse_sole_tilt_swing_start.npz``
(made as the unbounded study's start, from that start: data/solutions/README.md).  Solved to
IPOPT's tol 1e-6 (the solver's default since 2026-12-24) the release from the knee corridor ends
at a 74.6 deg swing knee, NLP objective 0.04044, the optimum the reference guess reaches (0.04042);
the 91.9 deg swing knee stored before (all five criteria) was a point where IPOPT stopped at tol
1e-4 (docs/collocation.md, "Tolerance").

Asserted, as in ``test_running_swing_start_physiology.py``: the file is a solution of today's
problem at equal weights with the deviations it was stored with (dev_ja 1.88, dev_grf 1.23 against
Hamner 3 m/s); IPOPT returns to it without moving it and a tighter tol does not lower it; flight
(17 % of the cycle), no higher impact peak and the half cycle (0.256 s within [0.25, 0.45]) hold;
the swing knee flexion (74.6 deg) and the active GRF peak (one 2.15 BW peak at 13 % of the cycle)
are strict xfails.

Slow: builds the study's problem.
"""

from __future__ import annotations

import pytest
from stored_solutions import stored_solution_tests
from test_running_physiology import running_criteria_of, running_criterion_tests

pytestmark = pytest.mark.slow

STUDY = "running_toes_compliant_falisse_sole_tilt_swing_start.toml"
SOLUTION = "running_toes_compliant_falisse_sole_tilt_swing_start.npz"

(test_the_stored_solution_is_the_study_s_best, test_the_warm_start_returns_to_the_stored_optimum,
 test_the_stored_optimum_is_converged,
 criteria) = stored_solution_tests(STUDY, SOLUTION, -1, [0.25, 0.25, 0.25, 0.25], 3.11,
                                   criteria_of=running_criteria_of)

test_every_running_criterion_is_listed, test_running_criterion = running_criterion_tests({
    "swing knee flexion >= 90 deg": "swing knee flexion 74.6 deg",
    "active GRF peak 2.2-3.0 BW in mid-stance": "one 2.15 BW peak at 13 % of the cycle",
})
