"""Issue 12's walking criteria of ``studies/walking_hierarchical_falisse2019_formulation.toml``'s own prediction.

That study is seed 000's hierarchical study on the lower level of
``studies/walking_falisse2019_formulation.toml`` (Falisse et al. 2019's cost, acceleration
scales and pelvis-tilt bounds, the metabolic heat driven by the activations as in their code):
a pattern search over the four weights from Falisse's own, minimising dev = dev_ja + dev_grf +
dev_tq against ``tidy_falisse2019.csv``.  Solved to IPOPT's tol 1e-6 (the solver's default
since 2026-12-24), it converges after 121 evaluations (339 s on 2 cores, beside another
job, 2026-12-24) at evaluation 107, w = [0.21875, 0.34375, 0.234375, 0.203125], dev 11.93,
the best it had at tol 1e-4 (11.92; docs/physiology.md, "The solver's tolerance").  Its solution is stored
(``data/solutions/walking_hierarchical_falisse2019_formulation_best.npz``, exported from the
study file with ``paretogait study export F.h5 --solution``; data/solutions/README.md says how
to regenerate it) and this module solves the study's problem at its weights, warm-started
from it.

What is asserted: the file is a solution of today's problem (same anchor token), IPOPT
returns to it in a few iterations without moving it, and the prediction meets the criteria
that held for the study: 10 of 15.  Those that do not are strict xfails with the measured
value.  (With the excitation-driven heat, whose optimum chatters, the same study reached 14 of
15 at dev 9.68; docs/physiology.md.)  Should a change to the model, objectives or solver move
the optimum, the iteration or distance check fails first, and the study is to be rerun and
the file regenerated.

Slow: builds the study's problem (its derivatives are compiled once per machine and cached).
"""

from __future__ import annotations

import pytest
from stored_solutions import stored_solution_tests
from test_gait_physiology import walking_cases, walking_criterion_tests

pytestmark = pytest.mark.slow

STUDY = "walking_hierarchical_falisse2019_formulation.toml"
SOLUTION = "walking_hierarchical_falisse2019_formulation_best.npz"

#: (criterion, None when it holds / the measured value when it does not)
CASES = walking_cases({
    "R^2 ankle >= 0.4": "ankle R^2 0.19",
    "dev_ja <= 3.5": "dev_ja 3.86",
    "dev_grf <= 3.5": "dev_grf 3.74",
    "knee flexes >= 8 deg in loading response": "loading-response flexion 0.5 deg",
    "dev_tq <= 3.5": "dev_tq 4.32",
})

(test_the_stored_solution_is_the_study_s_best, test_the_warm_start_returns_to_the_stored_optimum,
 test_the_stored_optimum_is_converged,
 criteria) = stored_solution_tests(STUDY, SOLUTION, 107, [0.21875, 0.34375, 0.234375, 0.203125], 11.93)
test_every_walking_criterion_is_listed, test_walking_criterion = walking_criterion_tests(CASES)
