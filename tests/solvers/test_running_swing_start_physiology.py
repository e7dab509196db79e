"""Issue 12's running criteria of ``studies/running_toes_compliant_falisse_sole_swing_start.toml``'s prediction.

That study is the lower level of ``studies/running_toes_compliant_falisse_sole.toml`` (toes,
compliant tendons, the Falisse 2019 foot, the sole level at -4 deg; 3.5 m/s, the four seed
objectives at equal weights, weighted Chebyshev, at that study's solved anchors) solved from a
stored local optimum of the same problem, ``data/solutions/running_toes_compliant_falisse_sole_swing_start.npz``:
the equal-weight problem solved with the knee held within +-1 SD of Hamner 3 m/s at 55-85 % of the
cycle, then again without that bound from there (``tests/benchmarks/corridor_diagnostic.py
... --window 55,85 --release --solution``; data/solutions/README.md).  The free problem stays there:
a local optimum with a 94.5 deg swing knee, its NLP objective 6.8 % above the optimum that the
reference guess reaches (75.5 deg, ``test_running_physiology.py``'s ``running_tcfs`` cases).

What is asserted: the file is a solution of today's problem (same anchor token) at equal weights
with the deviations it was stored with (dev_ja 2.06, dev_grf 2.30 against Hamner 3 m/s); IPOPT
returns to it in a few iterations (0 when it was stored) without moving it, so it is an optimum of
today's code; and its prediction meets all five running criteria against Hamner 4 m/s: flight
(34 % of the cycle), swing knee flexion 94.5 deg, one 2.62 BW vertical-GRF peak at 9 % of the
cycle (27 % of stance, past the 25 % where mid-stance begins: the narrowest margin), no higher
impact peak, half cycle 0.274 s within [0.25, 0.45].

Slow: builds the study's problem (its derivatives are compiled once per machine and cached).
"""

from __future__ import annotations

import pytest
from stored_solutions import stored_solution_tests
from test_running_physiology import running_criteria_of, running_criterion_tests

pytestmark = pytest.mark.slow

STUDY = "running_toes_compliant_falisse_sole_swing_start.toml"
SOLUTION = "running_toes_compliant_falisse_sole_swing_start.npz"

(test_the_stored_solution_is_the_study_s_best, test_the_warm_start_returns_to_the_stored_optimum,
 test_the_stored_optimum_is_converged,
 criteria) = stored_solution_tests(STUDY, SOLUTION, -1, [0.25, 0.25, 0.25, 0.25], 4.36,
                                   made_by="running_toes_compliant_falisse_sole.toml",
                                   criteria_of=running_criteria_of)

test_every_running_criterion_is_listed, test_running_criterion = running_criterion_tests()
