"""The gait2d toes variant (``[model] toes = true``) through collocation walking (issue 11, item 4).

``studies/walking_toes.toml`` is ``studies/walking_collocation.toml`` with the toes
variant; it is solved with the fixed anchors of ``tests/solvers/test_gait_physiology.py``
(those of the default model).  What holds is asserted; the physiology figures of the
solve (``tests/benchmarks/physiology_variant.py toes --study walking_toes.toml``) are
in docs/physiology.md, most issue-12 criteria do not hold yet.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_gait_physiology import NADIR, UTOPIA, solve_study

pytest.importorskip("casadi")


@pytest.mark.slow
def test_walking_with_toes_converges_and_uses_the_toes() -> None:
    from paretogait_plugins.solvers.collocation.physiology import gait_figures, walking_checks

    model, res = solve_study("walking_toes.toml", UTOPIA, NADIR)
    assert res.state == "COMPLETE", res.message
    assert model.toes is True
    lay = model.layout()
    mtp = np.degrees(res.trajectory.channel("q", lay.side_coordinate(0, "mtp"), cycle=True))
    # the toes bend in push-off (Falisse et al. 2022, case 40: MTP 0-38 deg; measured 0-36 deg)
    assert 20.0 < mtp.max() < 60.0 and mtp.min() > -5.0, (mtp.min(), mtp.max())
    # issue 4's walking criteria (stance fraction, two GRF peaks, swing knee flexion, depth) hold
    failed = [f"{what}: {value}" for what, ok, value in walking_checks(gait_figures(model, res.trajectory)) if not ok]
    assert not failed, "; ".join(failed)
