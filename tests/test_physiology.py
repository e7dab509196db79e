"""The issue-12 figures of ``paretogait.physiology`` on hand-made cycles of gait2d's signals."""

from __future__ import annotations

import numpy as np
import pytest

from paretogait.physiology import human_figures, running_criteria, walking_criteria
from paretogait.records import Trajectory
from paretogait.reference import Reference, ReferenceCurve

PCT = np.linspace(0.0, 100.0, 101)


@pytest.fixture(scope="module")
def model():
    from paretogait_plugins.models.gait2d import Gait2D

    return Gait2D(body_mass=62.0, height=1.70)


def _bumps(pct, spec):
    return sum(a * np.exp(-0.5 * ((pct - c) / w) ** 2) for a, c, w in spec)


def _walk_cycle(model, *, knee_hs=-5.0, spike=0.0, grf_scale=1.0):
    """A walking-like full cycle: right stance 0-60 %, double-hump GRF, knee flexing in loading."""
    lay = model.layout()
    W = model.weight
    nq = lay.nq
    q = np.zeros((nq, PCT.size))
    knee = knee_hs - _bumps(PCT, [(12.0, 12.0, 4.0), (72.0, 72.0, 9.0)])
    q[lay.index(lay.side_coordinate(0, "knee"))] = np.radians(knee)
    q[lay.index(lay.side_coordinate(0, "hip"))] = np.radians(25 * np.cos(2 * np.pi * PCT / 100))
    stance = PCT < 60.0
    fy = np.where(stance, grf_scale * _bumps(PCT, [(1.1, 15.0, 6.0), (1.1, 47.0, 6.0), (0.75, 31.0, 8.0)])
                  + _bumps(PCT, [(spike, 2.0, 1.0)]), 0.0) * W
    fy = np.where(stance & (PCT > 0.5), np.maximum(fy, 100.0), fy)
    fyl = np.roll(fy, 50)
    tau = np.zeros((nq, PCT.size))
    tau[lay.index(lay.side_coordinate(0, "knee"))] = 62.0 * 0.5 * _bumps(PCT, [(1.0, 12.0, 5.0)])
    cyc = {"q": q, "grf_r": np.vstack([0 * fy, fy]), "grf_l": np.vstack([0 * fyl, fyl]), "tau": tau}
    labels = {"q": tuple(model.coordinate_names()), "grf_r": ("Fx", "Fy"), "grf_l": ("Fx", "Fy"),
              "tau": tuple(model.coordinate_names())}
    t = np.linspace(0.0, 1.0, 3)
    return Trajectory(time=t, signals={}, labels=labels, percent=PCT, cycle=cyc)


def _reference_from(model, traj, quantities, sd=0.1):
    """A reference whose means are the trajectory itself (reference units), SD ``sd`` in those units."""
    maps = model.reference_maps()
    curves = {}
    for qn in quantities:
        m = maps[qn]
        sim = traj.channel(m.signal, m.channel, cycle=True)
        mean = (sim - m.offset) / m.scale  # in the map's unit (deg, BW, N*m/kg)
        curves[qn] = ReferenceCurve(qn, m.unit, PCT, mean, np.full(PCT.size, sd))
    return Reference(curves)


def test_a_trajectory_equal_to_the_reference_has_r2_one_and_dev_zero(model) -> None:
    traj = _walk_cycle(model)
    qs = ["hip_flexion", "knee_angle", "grf_vertical", "knee_moment"]
    g = human_figures(model, traj, _reference_from(model, traj, qs))
    for qn in qs:
        assert g["r2"][qn] == pytest.approx(1.0)
        assert g["dev"][qn] == pytest.approx(0.0, abs=1e-9)
    assert g["knee_moment_corr_early"] == pytest.approx(1.0)
    assert g["knee_moment_early_extensor"] is True


def test_a_curve_k_sd_off_gives_dev_k_and_the_term_means(model) -> None:
    traj = _walk_cycle(model)
    ref = _reference_from(model, traj, ["hip_flexion", "knee_angle", "ankle_angle"], sd=2.0)
    lay = model.layout()
    traj.cycle["q"][lay.index(lay.side_coordinate(0, "knee"))] += np.radians(3 * 2.0)  # 3 SD
    g = human_figures(model, traj, ref)
    assert g["dev"]["knee_angle"] == pytest.approx(3.0)
    assert g["dev"]["hip_flexion"] == pytest.approx(0.0, abs=1e-9)
    assert g["dev_ja"] == pytest.approx(1.0)  # (0 + 3 + 0) / 3
    assert g["r2"]["knee_angle"] < 1.0


def test_walking_figures_humps_knee_and_stance(model) -> None:
    g = human_figures(model, _walk_cycle(model, knee_hs=-5.0))
    assert len(g["grf_peaks_bw"]) == 2
    assert g["grf_peak_percent"][0] == pytest.approx(15.0, abs=1.5)
    assert all(1.0 < p < 1.3 for p in g["grf_peaks_bw"])
    assert g["stance_percent"] == pytest.approx(60.0, abs=1.0)
    assert g["knee_loading_flexion_deg"] == pytest.approx(12.0, abs=0.3)
    assert g["knee_max_deg"] == pytest.approx(-5.0, abs=0.2)
    assert g["knee_swing_flexion_deg"] == pytest.approx(77.0, abs=0.5)
    crit = {what: ok for what, ok, _ in walking_criteria(g)}
    assert crit["vertical GRF: two humps of 0.95-1.35 BW"]
    assert crit["knee never past 0 deg"]
    assert not crit["swing knee flexion 55-75 deg"]  # 77 deg


def test_the_landing_traction_is_the_largest_fore_aft_to_vertical_ratio_of_early_stance(model) -> None:
    """traction_early: max |Fx| / Fy over 0-15 % where Fy >= 0.1 BW; a skidding heel (braking force
    larger than the load) shows up, a ratio of small forces before that does not."""
    traj = _walk_cycle(model)
    fy = traj.cycle["grf_r"][1]
    W = model.weight
    traj.cycle["grf_r"][0] = -0.15 * fy  # a human-like landing: braking 15 % of the load
    assert human_figures(model, traj)["traction_early"] == pytest.approx(0.15)
    skid = (PCT >= 3) & (PCT <= 5)
    traj.cycle["grf_r"][0] = np.where(skid, -1.5 * fy, -0.15 * fy)
    loaded = skid & (fy >= 0.1 * W)
    assert loaded.any()
    assert human_figures(model, traj)["traction_early"] == pytest.approx(1.5)
    # the same ratio under 0.1 BW, or after 15 %, is not counted
    traj.cycle["grf_r"][0] = np.where((fy < 0.1 * W) | (PCT > 15), -3.0 * fy, -0.15 * fy)
    assert human_figures(model, traj)["traction_early"] == pytest.approx(0.15)


def test_a_heel_strike_spike_and_hyperextension_fail_their_criteria(model) -> None:
    g = human_figures(model, _walk_cycle(model, knee_hs=4.0, spike=1.5))
    assert g["grf_max_bw"] > 1.5
    assert g["knee_max_deg"] == pytest.approx(4.0, abs=0.1)
    crit = {what: ok for what, ok, _ in walking_criteria(g)}
    assert not crit["no vertical GRF above 1.5 BW"]
    assert not crit["knee never past 0 deg"]
    assert not crit["first hump at 8-25 % of the cycle"]  # the spike at 2 % is the first hump


def test_running_criteria_want_the_active_peak_in_mid_stance(model) -> None:
    g = human_figures(model, _walk_cycle(model, grf_scale=2.4))
    crit = {what: ok for what, ok, _ in running_criteria(g)}
    assert not crit["flight phase"]  # the stances overlap
    assert not crit["any impact peak lower than the active peak"]  # two equal humps


def test_run_figures_read_raw_samples_after_the_start(model) -> None:
    from paretogait.physiology import reflex_criteria, run_figures

    lay = model.layout()
    names = model.coordinate_names()
    t = np.arange(0.0, 3.0, 0.001)
    q = np.zeros((t.size, len(names)))
    knee = names.index(lay.side_coordinate(0, "knee"))
    q[:, knee] = np.radians(-30 + 35 * np.sin(2 * np.pi * t))  # -65 .. +5 deg
    q[t < 1.0, knee] = np.radians(20.0)  # the start (left out)
    q[:, names.index(lay.base.orientation)] = np.radians(-10.0)
    W = model.weight
    fy = np.where((t % 1.0) < 0.6, 1.2 * W, 0.0)
    fy[np.argmin(abs(t - 1.5))] = 2.0 * W  # one raw sample
    grf = np.stack([np.zeros_like(t), fy], axis=1)
    g = run_figures(model, t, q, names, grf, grf * 0.5)
    assert g["knee_max_deg"] == pytest.approx(5.0, abs=0.01)
    assert g["knee_flexion_max_deg"] == pytest.approx(65.0, abs=0.01)
    assert g["grf_max_bw"] == pytest.approx(2.0)
    assert g["pelvis_tilt_mean_deg"] == pytest.approx(-10.0)
    walk = {w: ok for w, ok, _ in reflex_criteria(g, running=False, speeds=(1.3, 1.2), target=1.3)}
    assert walk == {"speed within 10 % in both halves": True, "knee flexion >= 45 deg": True,
                    "vertical GRF peaks <= 1.6 BW raw": False, "knee never past +5 deg": True}
    run = {w: ok for w, ok, _ in reflex_criteria(g, running=True, speeds=(3.5, 3.0), target=3.5,
                                                  ref_tilt_mean_deg=-5.0)}
    assert run == {"speed within 10 % in both halves": False, "knee flexion >= 80 deg": False,
                   "vertical GRF <= 3.5 BW raw": True,
                   "pelvis tilt within 20 deg of the reference mean": True}


def test_running_criteria_name_a_half_cycle_at_a_duration_bound(model) -> None:
    g = human_figures(model, _walk_cycle(model, grf_scale=2.4))
    assert "half cycle not at a duration bound" not in {w for w, _, _ in running_criteria(g)}

    def at(T: float) -> bool:
        crit = {w: ok for w, ok, _ in running_criteria(g, half_cycle=T, duration_bounds=(0.25, 0.6))}
        return crit["half cycle not at a duration bound"]

    assert not at(0.250) and not at(0.2505) and not at(0.6)  # at (within 1 ms of) a bound
    assert at(0.34) and at(0.252)
