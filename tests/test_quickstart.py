"""The quick-start study and its twin-experiment reference (data/references/toy_twin.csv)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paretogait import Study, open_study, paths
from paretogait.config import load_study_file
from paretogait.testing.toy import twin_reference

QUICKSTART = paths.project_root() / "studies" / "quickstart.toml"
SHIPPED = paths.project_root() / "data" / "references" / "toy_twin.csv"
#: The known weights of the twin experiment (a point of the divisions = 6 lattice).
W_TRUE = [1 / 6, 2 / 6, 3 / 6]


def test_shipped_twin_reference_is_reproducible() -> None:
    spec = load_study_file(QUICKSTART)
    anchors = [o.params["anchor"] for o in spec.objectives]
    assert anchors == [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    text = twin_reference(W_TRUE, anchors, sd=0.1, scalarization=spec.scalarization.name)
    assert SHIPPED.read_bytes() == text.encode("utf-8")
    assert spec.reference is not None and spec.resolve(spec.reference.path) == SHIPPED


def test_quickstart_best_evaluation_is_the_known_weights(tmp_path: Path) -> None:
    text = QUICKSTART.read_text(encoding="utf-8").replace('kind = "process"', 'kind = "serial"')
    study_file = tmp_path / "quickstart.toml"
    study_file.write_text(text, encoding="utf-8")
    summary = Study.from_file(study_file, out=tmp_path / "q.h5").run(progress=False)
    st = open_study(tmp_path / "q.h5")
    rows = st.rows("search")
    assert summary.n_evaluations == 28 and summary.n_failed == 0  # binom(6 + 2, 2)
    dev = st.columns["deviations"][rows, 0]
    best = rows[np.argmin(dev)]
    assert summary.best_eval_id == st.columns["eval_id"][best]
    np.testing.assert_allclose(st.columns["w"][best], W_TRUE, atol=1e-12)
    # about 0 at the known weights (the CSV's 9 digits), far from 0 anywhere else
    assert dev.min() < 1e-6 and np.sort(dev)[1] > 0.1
