"""Twin experiment, reduced: a reference predicted at hidden weights, found again.

The walking problem of studies/twin_walking.toml reduced to two objectives
(activation rate and metabolic rate: one degree of freedom in w) on a
10-interval mesh, with cold solves from the standing guess
(``[study] warm_start = false``, ``guess = "standing"``: every evaluation
then depends on w alone) and a fixed normalisation (the anchors of this
reduced problem, solved once).  The lower level predicts a walk at
w* = [0.3, 0.7]; the prediction becomes a tidy reference
(:func:`paretogait.twin.twin_csv`, SD rule of data/references/README.md); a
second study evaluates w* and weights 0.2 away in L1 against it.  w* must be
the only one that predicts the reference (dev about 0), the others must be
told apart (dev > 0.1).

What this reduced problem does NOT support is a search recovering w*: on this
coarse mesh the deviation is not a smooth function of w (a pattern search
from equal weights, cold solves, found dev 36.5 at [0.5, 0.5] and 46.6 at
[0.35, 0.65], nearer w*; docs/benchmarks.md, "Twin experiment").  The search
side of twin experiments is tested on the analytic toy problem
(tests/test_searches.py) and measured at full size (docs/benchmarks.md).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from paretogait import Study, open_study
from paretogait.twin import twin_csv

ROOT = Path(__file__).resolve().parents[1]
W_STAR = [0.3, 0.7]
QUANTITIES = ["hip_flexion", "knee_angle", "ankle_angle", "grf_vertical", "grf_ap",
              "hip_moment", "knee_moment", "ankle_moment"]
# the anchors of the reduced problem (two objectives, 10 intervals, standing guess)
NORMALIZATION = """[normalization]
kind = "fixed"
utopia = [1.672718009087276e-06, 109.52346208616066]
nadir = [4.539937685773526, 152142.0403716566]
"""


def _reduced(weights: list[list[float]], reference: str) -> str:
    text = (ROOT / "studies" / "twin_walking.toml").read_text(encoding="utf-8")
    text = text.replace("mesh_intervals = 50", "mesh_intervals = 10\nguess = \"standing\"")
    text = text.replace("seed = 0\n", "seed = 0\nwarm_start = false\n", 1)
    text = re.sub(r'\[\[objectives\]\]\nname = "soft_max_activation"\n\n', "", text)
    text = re.sub(r'\[\[objectives\]\]\nname = "arm_activation"\n\n', "", text)
    text = re.sub(r"\[search\]\n(.*?\n)\n", f'[search]\nname = "fixed"\nweights = {weights}\n\n',
                  text, flags=re.DOTALL)
    text = text.replace("[reference]", NORMALIZATION + "\n[reference]", 1)
    return text.replace("{data}/references/twin_walking.csv", reference)


@pytest.mark.slow
def test_reduced_twin_reference_is_predicted_at_w_star_only(tmp_path: Path) -> None:
    falisse = str(ROOT / "data" / "references" / "tidy_falisse2019.csv")
    (tmp_path / "source.toml").write_text(_reduced([W_STAR], falisse))
    Study.from_file(tmp_path / "source.toml", out=tmp_path / "source.h5").run(progress=False)
    st = open_study(tmp_path / "source.h5")
    row = int(st.rows("search")[0])
    assert st.columns["state"][row] == "COMPLETE", st.columns["message"][row]
    ref = tmp_path / "twin.csv"
    ref.write_text(twin_csv(tmp_path / "source.h5", int(st.columns["eval_id"][row]), QUANTITIES,
                            sd_from=falisse))

    others = [[0.4, 0.6], [0.2, 0.8]]
    (tmp_path / "twin.toml").write_text(_reduced([W_STAR, *others], str(ref)))
    Study.from_file(tmp_path / "twin.toml", out=tmp_path / "twin.h5").run(progress=False)
    tw = open_study(tmp_path / "twin.h5")
    dev = {tuple(np.round(w, 6)): d.sum() for w, d, s in zip(
        tw.columns["w"], tw.columns["deviations"], tw.columns["state"]) if s == "COMPLETE"}
    assert len(dev) == 3
    assert dev[tuple(W_STAR)] < 1e-4  # the same cold solve: the reference itself
    for w in others:
        assert dev[tuple(w)] > 0.1, (w, dev)
    best = tw.best()
    assert best is not None and np.allclose(best.w, W_STAR)
