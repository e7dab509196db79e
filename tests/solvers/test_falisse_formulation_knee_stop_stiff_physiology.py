"""Issue 12's walking criteria of ``studies/walking_hierarchical_falisse2019_formulation_knee_stop_stiff.toml``'s own prediction.

That study is the knee-stop hierarchical study (``test_falisse_formulation_knee_stop_physiology.py``)
on the Falisse 2019 spheres with 2D_gait.osim's contact stiffness (``[model] contact =
"falisse2019_stiff"``), searched by the pattern search with a lattice search step
(``search_lattice = 8``: the 165 weight vectors of the Das-Dennis lattice, then the poll from
their best), solved to IPOPT's tol 1e-7: at the default 1e-6 the same study's best (evaluation
173, w = [0, 0.90625, 0.09375, 0], dev 9.32, 12 of 15) is a point 1.5 % above its optimum, and
the optimum there meets 11 (knee R^2 0.56, the early knee-moment correlation 0.25;
docs/physiology.md, "A stiffer foot contact, converged").  At 1e-7 it converges after 190
evaluations (715 s on 2 cores, 2026-12-24) at evaluation 179, w = [0, 0.890625, 0.109375, 0],
dev 9.45 (dev_ja 3.89, dev_grf 2.64, dev_tq 2.92), and meets 12 of 15 walking criteria: hip R^2
0.90, knee 0.71, ankle 0.56, the humps 1.08 and 1.09 BW (the first at 16 %), vertical-GRF R^2
0.95, the early knee moment extensor (correlation 0.95).  dev_ja (3.89), the loading-response
flexion (0.0 deg) and the stance (65.3 % of the cycle) are strict xfails.  The best's solution
is stored (``data/solutions/walking_hierarchical_falisse2019_formulation_knee_stop_stiff_best.npz``)
and this solves the study's problem at its weights warm-started from it.

Slow: builds the study's problem.
"""

from __future__ import annotations

import pytest
from stored_solutions import stored_solution_tests
from test_gait_physiology import walking_cases, walking_criterion_tests

pytestmark = pytest.mark.slow

STUDY = "walking_hierarchical_falisse2019_formulation_knee_stop_stiff.toml"
SOLUTION = "walking_hierarchical_falisse2019_formulation_knee_stop_stiff_best.npz"

#: (criterion, None when it holds / the measured value when it does not)
CASES = walking_cases({
    "dev_ja <= 3.5": "dev_ja 3.89",
    "knee flexes >= 8 deg in loading response": "loading-response flexion 0.0 deg",
    "stance 58-64 % of the cycle": "stance 65.3 %",
})

(test_the_stored_solution_is_the_study_s_best, test_the_warm_start_returns_to_the_stored_optimum,
 test_the_stored_optimum_is_converged,
 criteria) = stored_solution_tests(STUDY, SOLUTION, 179, [0.0, 0.890625, 0.109375, 0.0], 9.45)

test_every_walking_criterion_is_listed, test_walking_criterion = walking_criterion_tests(CASES)
