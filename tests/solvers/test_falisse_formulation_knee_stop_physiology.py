"""Issue 12's walking criteria of ``studies/walking_hierarchical_falisse2019_formulation_knee_stop.toml``'s own prediction.

That study is the hierarchical study on Falisse et al. 2019's formulation
(``test_falisse_formulation_hierarchical_physiology.py``) with gait2d's knee stop at 5 deg
flexion (``[model] knee_stop = -5``), on 50 mesh intervals.  Solved to IPOPT's tol 1e-6
(docs/collocation.md, "Tolerance"; at 1e-4 its warm solves stopped 25-30 % above their
optima, and the best then stored, evaluation 66, dev 8.54, 13 of 15, was such a point), it
converges after 90 evaluations (196 s on 2 cores, 2026-12-24) at evaluation 76,
w = [0.015625, 0.9375, 0.046875, 0], dev 9.40, and meets 11 of 15 walking criteria (hip R^2
0.95, ankle 0.62, vertical-GRF R^2 0.92, stance 63.3 %); knee R^2 (0.63), dev_ja (3.81), the
loading-response flexion (0.0 deg) and the early knee-moment correlation (0.59) are strict
xfails.  (On 100 intervals the study ends the same: dev 9.42, the same four misses.)  The best's solution is stored
(``data/solutions/walking_hierarchical_falisse2019_formulation_knee_stop_best.npz``) and this
solves the study's problem at its weights warm-started from it.

Slow: builds the study's problem.
"""

from __future__ import annotations

import pytest
from stored_solutions import stored_solution_tests
from test_gait_physiology import walking_cases, walking_criterion_tests

pytestmark = pytest.mark.slow

STUDY = "walking_hierarchical_falisse2019_formulation_knee_stop.toml"
SOLUTION = "walking_hierarchical_falisse2019_formulation_knee_stop_best.npz"

#: (criterion, None when it holds / the measured value when it does not)
CASES = walking_cases({
    "R^2 knee >= 0.7": "knee R^2 0.63",
    "dev_ja <= 3.5": "dev_ja 3.81",
    "knee flexes >= 8 deg in loading response": "loading-response flexion 0.0 deg",
    "knee moment extensor in early stance, corr >= 0.6": "extensor, correlation 0.59",
})

(test_the_stored_solution_is_the_study_s_best, test_the_warm_start_returns_to_the_stored_optimum,
 test_the_stored_optimum_is_converged,
 criteria) = stored_solution_tests(STUDY, SOLUTION, 76, [0.015625, 0.9375, 0.046875, 0.0], 9.40)

test_every_walking_criterion_is_listed, test_walking_criterion = walking_criterion_tests(CASES)
