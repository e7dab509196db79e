"""Full-cycle reconstruction and gait events (no NLP solve: fast)."""

from __future__ import annotations

import numpy as np
import pytest
from paretogait_plugins.models.gait2d import Gait2D
from paretogait_plugins.solvers.collocation.cycle import (
    full_cycle,
    gait_events,
    mirror_signal,
    resample_cycle,
)


@pytest.fixture(scope="module")
def model(gait2d) -> Gait2D:
    return gait2d


def test_mirror_swaps_sides_and_shifts_forward_position(model: Gait2D) -> None:
    sig = model.signals()
    q_labels = sig["q"].labels
    q = np.arange(len(q_labels), dtype=float)[:, None] * np.ones((1, 3))
    name, mq = mirror_signal(model, "q", q_labels, q, shift=0.7)
    assert name == "q"
    i = q_labels.index
    assert np.allclose(mq[i("hip_flexion_r")], q[i("hip_flexion_l")])
    assert np.allclose(mq[i("knee_angle_l")], q[i("knee_angle_r")])
    assert np.allclose(mq[i("pelvis_tx")], q[i("pelvis_tx")] + 0.7)
    grf = np.array([[1.0, 2.0], [3.0, 4.0]])
    other, same = mirror_signal(model, "grf_r", sig["grf_r"].labels, grf, shift=0.7)
    assert other == "grf_l" and np.allclose(same, grf)
    arms = sig["a_arms"].labels
    assert arms == ("arm_flex_r", "arm_flex_l")
    name, ma = mirror_signal(model, "a_arms", arms, np.array([[1.0], [2.0]]), shift=0.0)
    assert name == "a_arms" and np.allclose(ma.ravel(), [2.0, 1.0])


def test_full_cycle_second_half_is_the_mirrored_first(model: Gait2D) -> None:
    sig = model.signals()
    labels = {n: sig[n].labels for n in ("q", "grf_r", "grf_l")}
    t = np.linspace(0, 0.5, 6)
    rng = np.random.default_rng(0)
    q = rng.normal(size=(len(labels["q"]), 6))
    signals = {"q": q, "grf_r": rng.normal(size=(2, 6)), "grf_l": rng.normal(size=(2, 6))}
    t_full, full = full_cycle(model, signals, t, 0.6, labels)
    assert t_full.shape == (11,) and t_full[-1] == pytest.approx(1.0)
    assert np.allclose(full["grf_l"][:, 6:], signals["grf_r"][:, 1:])
    i = labels["q"].index
    assert np.allclose(full["q"][i("hip_flexion_r"), 6:], q[i("hip_flexion_l"), 1:])
    assert np.allclose(full["q"][i("pelvis_tx"), 6:], q[i("pelvis_tx"), 1:] + 0.6)


def test_gait_events_on_a_square_wave() -> None:
    t = np.linspace(0.0, 1.0, 1001)
    fy = np.where((t > 0.2) & (t < 0.8), 600.0, 0.0)
    ev = gait_events(t, fy, threshold=20.0)
    assert ev["heel_strike_time"] == pytest.approx(0.2, abs=2e-3)
    assert ev["stance_fraction"] == pytest.approx(0.6, abs=3e-3)


def test_resample_cycle_rotates_and_keeps_the_drift() -> None:
    t = np.linspace(0.0, 1.0, 201)
    periodic = np.sin(2 * np.pi * t)
    drifting = 2.0 * t  # moves 2 per period
    value = np.vstack([periodic, drifting])
    percent = np.linspace(0, 100, 11)
    out = resample_cycle(t, value, 0.25, percent, drift=np.array([0.0, 2.0]))
    assert np.allclose(out[0], np.sin(2 * np.pi * (0.25 + percent / 100)), atol=1e-3)
    assert np.allclose(out[1], 2.0 * (0.25 + percent / 100), atol=1e-9)
