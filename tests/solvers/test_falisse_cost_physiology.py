"""Issue 12's walking criteria of ``studies/walking_falisse2019_cost.toml``'s own prediction.

That study minimises Falisse et al. 2019's weighted-sum cost (metabolic rate squared,
activations squared, scaled joint accelerations, passive torques, torque-actuator
excitations, with the weights of their code; the study file derives the spans) on
gait2d with toes, compliant tendons, the Falisse 2019 foot and its sole at -4 deg,
with the GRF penalty above 1.4 BW (docs/physiology.md, "Falisse et al. 2019's cost
function").  Its normalisation is fixed in the file (no anchor solves), so the
study's own prediction is this one solve of its weights against
``tidy_falisse2019.csv``.  Criteria that hold are asserted; those that do not are
strict xfails with the measured value, so they fail when a change makes them hold;
"~" marks a criterion that lies near its threshold or depends on the optimum IPOPT
reaches (non-strict).  The prediction is the flexed-stance-knee local optimum that
the exact-Hessian solve from the reference guess reaches; a straight-knee optimum
of the same problem costs less (a limited-memory Hessian finds it: NLP objective
15.92 against 16.81, docs/physiology.md), so the knee criteria are non-strict and
this asserts the study's prediction, not a claim about what the cost selects.

Slow: one N = 50 solve (about 3 minutes on one core).
"""

from __future__ import annotations

import pytest
from test_gait_physiology import solve_study, walking_criteria_of, walking_criterion_tests

pytestmark = pytest.mark.slow

STUDY = "walking_falisse2019_cost.toml"

#: (criterion, None when it holds / the measured value when it does not); "~": non-strict
CASES = [
    ("R^2 hip >= 0.7", None),
    ("R^2 knee >= 0.7", "~holds here: knee R^2 0.74 (flexed-knee basin)"),
    ("R^2 ankle >= 0.4", "ankle R^2 -0.01"),
    ("dev_ja <= 3.5", "dev_ja 4.92"),
    ("vertical GRF: two humps of 0.95-1.35 BW", "humps 1.40, 0.96, 1.22 BW"),
    ("first hump at 8-25 % of the cycle", "first hump at 4 %"),
    ("no vertical GRF above 1.5 BW", None),
    ("R^2 vertical GRF >= 0.6", "vGRF R^2 0.50"),
    ("dev_grf <= 3.5", "dev_grf 6.33"),
    ("knee flexes >= 8 deg in loading response", "~4.3 deg"),
    ("knee never past 0 deg", "~holds here: -11.5 deg (flexed-knee basin)"),
    ("swing knee flexion 55-75 deg", "~swing knee 50.8 deg"),
    ("stance 58-64 % of the cycle", "~holds here: 58.4 % (near the threshold)"),
    ("knee moment extensor in early stance, corr >= 0.6", "~holds here: corr 0.62 (flexed-knee basin, near the threshold)"),
    ("dev_tq <= 3.5", "dev_tq 4.75"),
]


@pytest.fixture(scope="module")
def criteria() -> dict[str, tuple[bool, str]]:
    return walking_criteria_of(STUDY, *solve_study(STUDY))  # the file's fixed normalisation


test_every_walking_criterion_is_listed, test_walking_criterion = walking_criterion_tests(CASES)
