"""Corridor bounds (``collocation.corridor.corridor_bounds``): mean +- k SD per node, optionally in one phase window.

Fast: no solve; gait2d and the shipped Falisse 2019 reference.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from paretogait_plugins.solvers.collocation.corridor import corridor_bounds

from paretogait.errors import InputError
from paretogait.reference import load_reference

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def setting():
    from paretogait_plugins.models.gait2d.model import Gait2D

    model = Gait2D(body_mass=62.0, height=1.70)
    reference = load_reference(ROOT / "data" / "references" / "tidy_falisse2019.csv")
    return model, reference


def _knee(model, reference, N, **kw):
    names = model.layout().coordinate_names
    b = corridor_bounds(model, reference, ["knee_angle"], N, **kw)
    return b, names.index("knee_angle_r"), names.index("knee_angle_l")


def test_the_corridor_is_the_reference_band_on_both_sides(setting) -> None:
    model, reference = setting
    N = 50
    b, r, l = _knee(model, reference, N, k_sd=1.0)
    assert set(b) == {r, l}
    curve = reference.get("knee_angle")
    for idx, phase in ((r, np.linspace(0, 50, N + 1)), (l, np.linspace(50, 100, N + 1))):
        c = curve.resample(phase)
        mid = np.radians(np.asarray(c.mean))
        half = np.radians(np.asarray(c.sd))
        lo, hi = b[idx]
        np.testing.assert_allclose(0.5 * (lo + hi), mid, atol=1e-12)
        np.testing.assert_allclose(0.5 * (hi - lo), half, atol=1e-12)


def test_a_window_frees_the_nodes_outside_it(setting) -> None:
    model, reference = setting
    N = 50
    full, r, l = _knee(model, reference, N)
    held, _, _ = _knee(model, reference, N, window=(60.0, 80.0))
    left_phase = np.linspace(50, 100, N + 1)
    # the right knee's first half cycle (0-50 %) lies outside 60-80 %: free at every node
    assert np.all(np.isneginf(held[r][0])) and np.all(np.isposinf(held[r][1]))
    # the mirrored side carries 50-100 %: held inside the window, free outside, the band unchanged
    inside = (left_phase >= 60.0) & (left_phase <= 80.0)
    assert inside.sum() == 21
    for k in (0, 1):
        np.testing.assert_array_equal(held[l][k][inside], full[l][k][inside])
        assert np.all(np.isinf(held[l][k][~inside]))


@pytest.mark.parametrize("window", [(80.0, 60.0), (-1.0, 20.0), (50.0, 101.0), (30.0, 30.0)])
def test_a_bad_window_is_an_input_error(setting, window) -> None:
    model, reference = setting
    with pytest.raises(InputError, match="window"):
        corridor_bounds(model, reference, ["knee_angle"], 10, 1.0, window)
