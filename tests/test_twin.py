"""Twin experiment, reduced: a reference predicted at hidden weights, recovered by the searches.

The walking problem of studies/twin_walking.toml, reduced to two objectives
(activation rate and metabolic rate: one degree of freedom in w) on a
10-interval mesh: the lower level predicts a walk at w* = [0.3, 0.7], the
prediction becomes a tidy reference (paretogait.twin, SD rule of
data/references/README.md), and pattern_search and cmaes, started from equal
weights, must find w* within 0.1 in L1 distance.  Every solve is cold, from
the standing guess (``[study] warm_start = false``, ``guess = "standing"``):
with warm starts and a reference-informed guess the predicted walk depends on
the search's path and on the reference, not on w alone, and a first run of
this test found dev = 35 at weights 0.09 from w* (w* itself was polled, and
predicted another walk than the one the reference was made from).  The
anchors are solved
once, by the study that makes the reference, and reused by both searches
(``[normalization] anchors_from``).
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


def _reduced(search: str, reference: str, anchors_from: Path | None = None) -> str:
    text = (ROOT / "studies" / "twin_walking.toml").read_text(encoding="utf-8")
    # anchors: solved by the source study (not written to the user's cache), then reused
    norm = "[normalization]\ncache = false\n"
    if anchors_from is not None:
        norm += f'anchors_from = "{anchors_from}"\n'
    text = text.replace("[reference]", norm + "\n[reference]", 1)
    text = text.replace("mesh_intervals = 50", "mesh_intervals = 10\nguess = \"standing\"")
    text = text.replace("seed = 0\n", "seed = 0\nwarm_start = false\n", 1)
    text = re.sub(r'\[\[objectives\]\]\nname = "soft_max_activation"\n\n', "", text)
    text = re.sub(r'\[\[objectives\]\]\nname = "arm_activation"\n\n', "", text)
    text = re.sub(r"\[search\]\n(.*?\n)\n", "[search]\n" + search + "\n\n", text, flags=re.DOTALL)
    return text.replace("{data}/references/twin_walking.csv", reference)


@pytest.fixture(scope="module")
def twin(tmp_path_factory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("twin")
    src = tmp / "source.toml"
    src.write_text(_reduced(f'name = "fixed"\nweights = [{W_STAR}]',
                            str(ROOT / "data" / "references" / "tidy_falisse2019.csv")))
    Study.from_file(src, out=tmp / "source.h5").run(progress=False)
    st = open_study(tmp / "source.h5")
    row = st.rows("search")[0]
    assert st.columns["state"][row] == "COMPLETE"
    ref = tmp / "twin.csv"
    ref.write_text(twin_csv(tmp / "source.h5", int(st.columns["eval_id"][row]), QUANTITIES,
                            sd_from=ROOT / "data" / "references" / "tidy_falisse2019.csv"))
    return tmp, ref


@pytest.mark.slow
@pytest.mark.parametrize(
    "search",
    [
        ("name = \"pattern_search\"\ninitial_mesh = 0.15\nmesh_tol = 0.01\nfunction_tol = 0.0\n"
         "max_evaluations = 14"),
        "name = \"cmaes\"\npopsize = 4\nsigma0 = 0.8\nmax_evaluations = 16\ntol_x = 0.02",
    ],
)
def test_reduced_twin_recovers_w_star(twin, search: str) -> None:
    tmp, ref = twin
    name = search.split('"')[1]
    study = tmp / f"{name}.toml"
    study.write_text(_reduced(search, str(ref), anchors_from=tmp / "source.h5"))
    summary = Study.from_file(study, out=tmp / f"{name}.h5").run(progress=False)
    assert summary.n_new_anchors == 0  # reused from the source study
    st = open_study(tmp / f"{name}.h5")
    assert st.normalization_source == f"study:{tmp / 'source.h5'}"
    best = st.best()
    assert best is not None
    assert np.abs(best.w - W_STAR).sum() < 0.1, (best.w, best.dev)
    assert best.dev < 0.5
