"""Issue 12's walking criteria of ``studies/walking_toes_compliant_falisse_sole_qdd.toml``'s own prediction.

That study is ``walking_toes_compliant_falisse_sole.toml`` with Falisse et al. 2019's
joint-acceleration term at weight 0.01 (``[solver] regularization``; docs/physiology.md,
"The joint-acceleration term").  The prediction is solved with the study's own anchors
(its run of 2026-12-23, the file's normalization), equal weights, against
``tidy_falisse2019.csv``.  Criteria that hold are asserted; those that do not are
strict xfails with the measured value, so they fail when a change makes them hold;
"~" marks a criterion that depends on the basin the solve reaches or lies near its
threshold (non-strict: the optimum IPOPT reaches depends on the CPU, docs/physiology.md).  The prediction is the flexed-knee local optimum
that the reference guess reaches; a straight-knee optimum of the same problem costs
less (docs/physiology.md, "The joint-acceleration term"), so this asserts the study's
prediction, not a claim about what the objectives select.

Slow: one N = 50 solve (about 30 s on one core).
"""

from __future__ import annotations

import pytest
from test_gait_physiology import solve_study, walking_criteria_of, walking_criterion_tests

pytestmark = pytest.mark.slow

STUDY = "walking_toes_compliant_falisse_sole_qdd.toml"
#: anchors of the study's run of 2026-12-23 (its file's normalization/utopia and /nadir)
QDD_UTOPIA = [1.0841549134806758e-55, 2.822141593891794e-07, 0.06991470925865069, 1117.2935863278838]
QDD_NADIR = [2.2766744568813166, 0.09976489798232492, 441.38207036245603, 287168.3594576488]

#: (criterion, None when it holds / the measured value when it does not); "~": non-strict, because
#: the criterion depends on which of two basins the solve reaches (the flexed-knee one measured here
#: on AMD EPYC, or the straight-knee one of neighbouring weights, docs/physiology.md), or lies near
#: its threshold
CASES = [
    ("R^2 hip >= 0.7", "hip R^2 -0.20 (pelvis tilted -16.7 deg forward)"),
    ("R^2 knee >= 0.7", "~holds here: knee R^2 0.72 (flexed-knee basin, near the threshold)"),
    ("R^2 ankle >= 0.4", "~ankle R^2 -1.05"),
    ("dev_ja <= 3.5", "dev_ja 7.60"),
    ("vertical GRF: two humps of 0.95-1.35 BW", "humps 1.40, 1.19 BW"),
    ("first hump at 8-25 % of the cycle", "first hump at 6 %"),
    ("no vertical GRF above 1.5 BW", None),
    ("R^2 vertical GRF >= 0.6", "~vGRF R^2 0.33"),
    ("dev_grf <= 3.5", "dev_grf 6.12"),
    ("knee flexes >= 8 deg in loading response", "~holds here: 11.8 deg (flexed-knee basin)"),
    ("knee never past 0 deg", "~holds here: -17.5 deg (flexed-knee basin)"),
    ("swing knee flexion 55-75 deg", None),
    ("stance 58-64 % of the cycle", "~stance 55.0 % (half cycle 0.414 s)"),
    ("knee moment extensor in early stance, corr >= 0.6", "~holds here: corr 0.78 (flexed-knee basin)"),
    ("dev_tq <= 3.5", "dev_tq 4.85"),
]



@pytest.fixture(scope="module")
def criteria() -> dict[str, tuple[bool, str]]:
    return walking_criteria_of(STUDY, *solve_study(STUDY, QDD_UTOPIA, QDD_NADIR))


test_every_walking_criterion_is_listed, test_walking_criterion = walking_criterion_tests(CASES)
