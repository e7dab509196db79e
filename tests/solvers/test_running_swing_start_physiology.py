"""Issue 12's running criteria of ``studies/running_toes_compliant_falisse_sole_swing_start.toml``'s prediction.

That study is the lower level of ``studies/running_toes_compliant_falisse_sole.toml`` (toes,
compliant tendons, the Falisse 2019 foot, the sole level at -4 deg; 3.5 m/s, the four seed
objectives at equal weights, weighted Chebyshev, at that study's solved anchors) solved from a
stored solution of the same problem, ``data/solutions/running_toes_compliant_falisse_sole_swing_start.npz``:
the equal-weight problem solved with the knee held within +-1 SD of Hamner 3 m/s at 55-85 % of the
cycle, then again without that bound from there (``tests/benchmarks/corridor_diagnostic.py
... --window 55,85 --release --solution``; data/solutions/README.md).  Solved to IPOPT's tol 1e-6
(the solver's default since 2026-12-24) the release does not keep the data's swing knee: it ends
at a 73.4 deg swing knee, NLP objective 0.0397, below the reference guess's optimum (0.0468).  The
deep-swing-knee "local optimum" stored before (94.5 deg, all five criteria) was a point 29 %
above its optimum where IPOPT stopped at tol 1e-4 (docs/collocation.md, "Tolerance").

What is asserted: the file is a solution of today's problem (same anchor token) at equal weights
with the deviations it was stored with (dev_ja 2.09, dev_grf 1.21 against Hamner 3 m/s); IPOPT
returns to it without moving it and a tighter tol does not lower it, so it is an optimum of
today's code; and its prediction against Hamner 4 m/s: flight (20 % of the cycle), no higher
impact peak and the half cycle (0.260 s within [0.25, 0.45]) hold; the swing knee flexion (73.4
deg) and the active GRF peak (one 2.19 BW peak at 13 % of the cycle) are strict xfails.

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
 criteria) = stored_solution_tests(STUDY, SOLUTION, -1, [0.25, 0.25, 0.25, 0.25], 3.30,
                                   made_by="running_toes_compliant_falisse_sole.toml",
                                   criteria_of=running_criteria_of)

test_every_running_criterion_is_listed, test_running_criterion = running_criterion_tests({
    "swing knee flexion >= 90 deg": "swing knee flexion 73.4 deg",
    "active GRF peak 2.2-3.0 BW in mid-stance": "one 2.19 BW peak at 13 % of the cycle",
})
