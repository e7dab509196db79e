"""A third-party distribution registers an objective through a real entry point
and a study uses it, in worker processes too."""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from paretogait import Study, open_study, registry

MODULE = '''
"""A third party's objective: squared distance of the toy point's first coordinate to 2."""
import casadi as ca
from paretogait.interfaces import Objective


class FirstCoordinate(Objective):
    kind = "terminal"
    signals = ("x",)
    per_distance = False

    def __init__(self, *, target: float = 2.0) -> None:
        self.target = target

    def _integrand(self, s):
        return (s["x"][0] - self.target) ** 2
'''


@pytest.fixture
def third_party(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    site = tmp_path / "site"
    dist = site / "pg_thirdparty-1.2.3.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: pg-thirdparty\nVersion: 1.2.3\n")
    (dist / "entry_points.txt").write_text(
        "[paretogait.objectives]\nfirst_coordinate = pg_thirdparty_mod:FirstCoordinate\n"
    )
    (site / "pg_thirdparty_mod.py").write_text(textwrap.dedent(MODULE))
    monkeypatch.syspath_prepend(str(site))
    registry.refresh()
    yield
    sys.modules.pop("pg_thirdparty_mod", None)
    registry.refresh()


@pytest.mark.parametrize("executor", ["serial", "process"])
def test_third_party_objective_in_a_study(third_party, write_study, tmp_path: Path,
                                          executor: str) -> None:
    entry = registry.entries("objectives")["first_coordinate"]
    assert entry.ok and entry.distribution == "pg-thirdparty" and entry.version == "1.2.3"
    path = write_study(f'''
        [model]
        name = "toy_point"
        [[objectives]]
        name = "toy_distance"
        anchor = [0.0, 0.0]
        [[objectives]]
        name = "first_coordinate"
        target = 2.0
        [solver]
        name = "toy_analytic"
        [search]
        name = "fixed"
        weights = [[0.5, 0.5]]
        [executor]
        kind = "{executor}"
        workers = 1
    ''')
    Study.from_file(path, out=tmp_path / "s.h5").run(progress=False)
    st = open_study(tmp_path / "s.h5")
    assert set(st.columns["state"]) == {"COMPLETE"}
    plugins = {(p["family"], p["name"]): p for p in __import__("json").loads(st.attrs["plugins"])}
    assert plugins[("objectives", "first_coordinate")]["distribution"] == "pg-thirdparty"
    assert plugins[("objectives", "first_coordinate")]["params"] == {"target": 2.0}
    # anchors: J1(e1)=0, J2(e1)=4; J1(e2)=4, J2(e2)=0 -> Chebyshev at w=(.5,.5): x=(1,0), J=(1,1)
    row = st.rows("search")[0]
    np.testing.assert_allclose(st.columns["F"][row], [1.0, 1.0], atol=1e-6)


def test_unknown_setting_of_a_third_party_plugin(third_party) -> None:
    from paretogait.errors import ConfigError

    with pytest.raises(ConfigError, match=r"objectives\[1\]\.targt: unknown setting.*target"):
        registry.create("objectives", "first_coordinate", {"targt": 1.0}, where="objectives[1]")
