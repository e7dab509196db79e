"""Issue 12's running criteria of ``studies/running_toes_compliant_falisse_sole_tilt_swing_start.toml``'s prediction.

That study is ``running_toes_compliant_falisse_sole_swing_start.toml`` with Falisse et al.
2019's pelvis-tilt bounds from its reference (the extremes of Hamner 3 m/s's mean pelvis tilt
widened by twice their range: [-16.33, 7.97] deg), every solve started from a stored local
optimum of this bounded problem, ``data/solutions/running_toes_compliant_falisse_sole_tilt_swing_start.npz``
(made as the unbounded study's start, from that start: data/solutions/README.md).  With the bound
the deep-swing-knee optimum's NLP objective (0.05353) is below that of the optimum the reference
guess reaches (0.05456, swing knee 76.8 deg, 3 of 5), and its shape is closer to the data than the
unbounded one's (hip R^2 0.61 against 0.34, vertical GRF R^2 0.93 against 0.89, pelvis tilt
-15.1 deg against -20.6; against Hamner 4 m/s).

Asserted, as in ``test_running_swing_start_physiology.py``: the file is a solution of today's
problem at equal weights with the deviations it was stored with (dev_ja 1.72, dev_grf 1.78 against
Hamner 3 m/s); IPOPT returns to it in a few iterations without moving it; and the five running
criteria: flight (32 % of the cycle), swing knee flexion 91.9 deg (the narrowest margin), one
2.45 BW peak at 9 % of the cycle, no higher impact peak, half cycle 0.267 s within [0.25, 0.45].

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
 criteria) = stored_solution_tests(STUDY, SOLUTION, -1, [0.25, 0.25, 0.25, 0.25], 3.50,
                                   criteria_of=running_criteria_of)

test_every_running_criterion_is_listed, test_running_criterion = running_criterion_tests()
