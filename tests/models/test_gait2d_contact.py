"""gait2d contact models ([model] contact = "<name>"): the cited spheres, and both views see the same foot."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("casadi")
mujoco = pytest.importorskip("mujoco")

from paretogait_plugins.models.gait2d import Gait2D
from paretogait_plugins.models.gait2d.contact_views import (
    casadi_rest_depth,
    flat_stance,
    mujoco_rest_depth,
)
from paretogait_plugins.models.gait2d.parameters import read_toml

from paretogait.errors import InputError

#: Falisse et al. 2019, 3dpredictsim ExternalFunctions/PredSim.cpp: sphere -> (body, x in that body's frame)
FALISSE2019_X = {"s1": ("calcn", 0.00190115788407966), "s2": ("calcn", 0.148386399942063),
                 "s3": ("calcn", 0.133001170607051), "s4": ("toes", 0.06),
                 "s5": ("calcn", 0.0662346661991635), "s6": ("toes", 0.045)}


@pytest.fixture(scope="module")
def fal() -> Gait2D:
    """The studies' subject with the Falisse 2019 foot."""
    return Gait2D(body_mass=62.0, height=1.70, contact="falisse2019")


@pytest.fixture(scope="module")
def stance(fal: Gait2D) -> np.ndarray:
    return flat_stance(fal)


#: the calibrated contact models, with their measured standing sinkage (m; rigid flat-footed body, 62 kg)
#: bounds and the drop-test tolerances stated in the parameter file (RMS difference, BW; MuJoCo's least GRF
#: after the peak, BW: the calibration keeps it >= 0.4 with the stiff law)
CALIBRATED = {"falisse2019": {"depth": (0.005, 0.016), "drop_rms": 0.45, "least_mujoco": 0.4},
              "falisse2019_stiff": {"depth": (0.0015, 0.006), "drop_rms": 0.70, "least_mujoco": 0.35}}


@pytest.fixture(scope="module", params=list(CALIBRATED))
def calibrated(request) -> tuple[Gait2D, np.ndarray, dict]:
    """(the studies' subject on a calibrated contact model, its flat stance, its tolerances)."""
    model = Gait2D(body_mass=62.0, height=1.70, contact=request.param)
    return model, flat_stance(model), CALIBRATED[request.param]


def test_the_default_contact_is_the_model_as_before() -> None:
    a, b = Gait2D(), Gait2D(contact="default")
    assert a.mjcf() == b.mjcf()
    assert a.parameters().spheres == b.parameters().spheres and a.parameters().contact == b.parameters().contact
    assert [s.name for s in a.parameters().spheres] == ["heel_r", "ball_r", "heel_l", "ball_l"]
    assert a.parameters().contact["stiffness"] == 6135552.0
    assert "priority" not in a.mjcf() and "cone" not in a.mjcf()  # the MuJoCo contact is MuJoCo's default one
    assert 'solref="0.02 1.0"' in a.mjcf()


def test_falisse2019_spheres_and_law_are_the_cited_ones(fal: Gait2D) -> None:
    P = fal.parameters()
    assert [s.name for s in P.spheres if s.side == "r"] == ["s1_r", "s5_r", "s3_r", "s2_r", "s6_r", "s4_r"]
    assert len(P.spheres) == 12 and {s.radius for s in P.spheres} == {0.032}
    assert {s.body for s in P.spheres} == {"foot_r", "foot_l"}  # toes welded to the foot, as in the source
    c = P.contact
    assert (c["stiffness"], c["dissipation"], c["static_friction"], c["dynamic_friction"],
            c["viscous_friction"], c["transition_velocity"]) == (1e6, 2.0, 0.8, 0.8, 0.5, 0.2)
    raw = read_toml(fal.parameter_path())
    mtp = raw["toes"]["mtp_in_calcn"][0]
    s_foot = P.scales["foot"]
    calcn_x = raw["moco"]["calcn_in_talus"][0]
    for s in P.spheres:
        body, x = FALISSE2019_X[s.name[:-2]]
        x_calcn = x + (mtp if body == "toes" else 0.0)
        assert s.pos[0] == pytest.approx(s_foot * (calcn_x + x_calcn), rel=1e-12)
    # every sphere's bottom lies on gait2d's sole line (bottoms of the default heel and ball spheres)
    d = raw["contact"]["spheres"]
    heel = np.array(d["heel"]["location_moco"]) - [0.0, d["heel"]["radius"]]
    ball = np.array(d["ball"]["location_moco"]) - [0.0, d["ball"]["radius"]]
    slope = (ball[1] - heel[1]) / (ball[0] - heel[0])
    for name, s in raw["contact_models"]["falisse2019"]["spheres"].items():
        loc = np.array(s.get("location_moco", np.add(s.get("location_toes_moco", [0, 0]), raw["toes"]["mtp_in_calcn"])))
        assert loc[1] - s["radius"] == pytest.approx(heel[1] + slope * (loc[0] - heel[0]), abs=1e-12), name


def test_the_stiff_model_is_the_falisse_foot_with_2d_gait_osims_stiffness(fal: Gait2D) -> None:
    """falisse2019_stiff: the same spheres (spheres_from), E = 3 067 776 N/m^2 of 2D_gait.osim, the rest of the law
    alike, and a Hertz force (4/3) k^(3/2) sqrt(R) d^(3/2), k = E^(2/3)/2, that is E / 1e6 = 3.07 times as large."""
    stiff = Gait2D(body_mass=62.0, height=1.70, contact="falisse2019_stiff")
    P, F = stiff.parameters(), fal.parameters()
    assert P.spheres == F.spheres and P.bodies == F.bodies
    assert P.contact["stiffness"] == 3067776.0
    assert {k: v for k, v in P.contact.items() if k != "stiffness"} == \
        {k: v for k, v in F.contact.items() if k != "stiffness"}
    assert P.mujoco["stiffness"] != F.mujoco["stiffness"]  # its own MuJoCo calibration
    # the CasADi law: at 1 cm depth and rest one sphere carries 3.07 times the soft one's force
    forces = []
    for model in (fal, stiff):
        view = model.casadi_view()
        q = flat_stance(model)
        depth0 = float(np.min(np.asarray(view.contact(q, np.zeros(view.nq))[4])))
        q[1] -= 0.01 + depth0  # every sphere 1 cm below the floor (the flat foot)
        _f, grf_r, _grf_l, _tau, depth, _pt = view.contact(q, np.zeros(view.nq))
        np.testing.assert_allclose(np.asarray(depth).ravel(), 0.01, atol=1e-6)
        forces.append(float(grf_r[1]))
    assert forces[1] / forces[0] == pytest.approx(3.067776, rel=1e-3)


@pytest.mark.parametrize("speed", [0.0, 0.05, 0.5, 2.0])
def test_slip_power_is_the_work_rate_of_the_friction(fal: Gait2D, stance: np.ndarray, speed: float) -> None:
    """The signal slip_power (W) of the standing body sliding forward at ``speed``: every sphere's friction
    force times the speed, >= 0, zero at rest; from contact.py's law (mu(v) F_N, no second copy)."""
    view = fal.casadi_view()
    q = stance.copy()
    q[1] -= casadi_rest_depth(fal, stance)
    qd = np.zeros(view.nq)
    qd[0] = speed  # every point of the rigid body moves forward at `speed`
    f, *_ = view.contact(q, qd)
    friction = np.asarray(f)[0]  # the spheres' fore-aft forces
    names = view.signal_names
    nq, na, nt = view.nq, len(fal.muscle_names()), len(fal.torque_actuator_names())
    out = view.functions["signals"](q, qd, np.zeros(nq), np.full(na, 0.1), np.full(na, 0.1), np.zeros(nt),
                                    np.zeros(nt), np.zeros(0), np.zeros(0))
    power = float(out[names.index("slip_power")])
    assert power == pytest.approx(-float(np.sum(friction)) * speed, rel=1e-9, abs=1e-12)
    assert power >= 0.0
    if speed > 0.2:  # beyond the transition velocity: mu_d + mu_v v of the load (1 BW), times v
        c = fal.parameters().contact
        mu = c["dynamic_friction"] + c["viscous_friction"] * speed
        assert power == pytest.approx(mu * fal.weight * speed, rel=0.05)


@pytest.mark.parametrize("contact", list(CALIBRATED))
@pytest.mark.parametrize("toes", [False, True])
def test_a_relaxed_drop_is_stable_at_1_ms(contact: str, toes: bool) -> None:
    """The flat-footed relaxed body dropped 2 cm, 0.6 s of Euler steps at the file's 1 ms: finite, no
    MuJoCo warning, at rest (|qdot| < 5).  (At 2 ms the toes variant blows up on both contacts: README.)"""
    m = Gait2D(body_mass=62.0, height=1.70, contact=contact, toes=toes)
    q = flat_stance(m)
    q[m.coordinate_names().index("pelvis_ty")] += 0.02
    mv = m.mujoco_view()
    assert mv.model.opt.timestep == 0.001
    sim = mv.simulator()
    sim.reset(q)
    nm, na = m.casadi_view().nm, m.casadi_view().na
    for _ in range(600):
        sim.step(np.zeros(nm), np.zeros(na))
    assert np.all(np.isfinite(sim.q)) and np.max(np.abs(sim.qdot)) < 5.0, sim.qdot
    assert sim.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0


def test_spheres_from_is_checked(tmp_path) -> None:
    from paretogait_plugins.models.gait2d.model import default_parameter_file

    text = default_parameter_file().read_text()
    marker = 'spheres_from = "falisse2019"'
    assert marker in text
    for replacement, message in (('spheres_from = "falisse2019_stiff"', "must name another contact model"),
                                 ('spheres_from = "moco"', "must name another contact model"),
                                 ("", "gives neither 'spheres' nor 'spheres_from'"),
                                 (marker + "\n[contact_models.falisse2019_stiff.spheres.s1]\n"
                                  "location_moco = [0.0, 0.0]\nradius = 0.03", "either 'spheres' or 'spheres_from'")):
        bad = tmp_path / "p.toml"
        bad.write_text(text.replace(marker, replacement))
        with pytest.raises(InputError, match=message):
            Gait2D(contact="falisse2019_stiff", parameter_file=str(bad)).parameters()


def test_the_foot_segment_does_not_change_with_the_contact(gait2d, fal: Gait2D) -> None:
    a = Gait2D(body_mass=62.0, height=1.70).parameters()
    assert a.bodies == fal.parameters().bodies


def test_toes_variant_carries_the_toe_spheres_on_the_toe_segment() -> None:
    rigid = Gait2D(contact="falisse2019")
    toes = Gait2D(contact="falisse2019", toes=True)
    P = toes.parameters()
    assert [(s.name, s.body) for s in P.spheres if s.side == "r"] == [
        ("s1_r", "foot_r"), ("s5_r", "foot_r"), ("s3_r", "foot_r"), ("s2_r", "foot_r"),
        ("s6_r", "toes_r"), ("s4_r", "toes_r")]
    # with straight toes every sphere is where the rigid foot has it
    q = np.zeros(14)
    q[1], q[6], q[9] = 0.9, 0.2, -0.1
    pos_t = np.asarray(toes.casadi_view().kinematics(q=q)["sphere_pos"])
    pos_r = np.asarray(rigid.casadi_view().kinematics(q=q[:12])["sphere_pos"])
    np.testing.assert_allclose(pos_t, pos_r, atol=1e-14)


def test_an_unknown_contact_model_is_an_input_error() -> None:
    with pytest.raises(InputError, match="'contact' parameter of gait2d must be one of default, falisse2019"):
        Gait2D(contact="moco").parameters()
    with pytest.raises(InputError, match="contact"):
        Gait2D(contact=3).parameters()


def test_a_sphere_needs_exactly_one_frame(tmp_path) -> None:
    from paretogait_plugins.models.gait2d.model import default_parameter_file

    text = default_parameter_file().read_text()
    text = text.replace("location_toes_moco = [0.045,", "location_moco = [0.0, 0.0]\nlocation_toes_moco = [0.045,")
    bad = tmp_path / "p.toml"
    bad.write_text(text)
    with pytest.raises(InputError, match="s6.*exactly one of location_moco, location_toes_moco"):
        Gait2D(contact="falisse2019", parameter_file=str(bad)).parameters()


def test_a_contact_model_needs_every_law_entry(tmp_path) -> None:
    from paretogait_plugins.models.gait2d.model import default_parameter_file

    text = default_parameter_file().read_text()
    marker = "[contact_models.falisse2019]\nstiffness = 1000000.0"
    assert marker in text
    bad = tmp_path / "p.toml"
    bad.write_text(text.replace(marker, "[contact_models.falisse2019]"))
    with pytest.raises(InputError, match="'falisse2019' lacks the contact-law entries stiffness"):
        Gait2D(contact="falisse2019", parameter_file=str(bad)).parameters()


# ------------------------------------------------------------- the two views
@pytest.mark.parametrize("load", [0.0, 0.5, 1.0, 2.0])
def test_both_views_sink_equally_under_a_load(calibrated, load: float) -> None:
    """The force-depth relation at rest: the flat-footed body under (1 + load) body weights."""
    fal, stance, tol = calibrated
    casadi = casadi_rest_depth(fal, stance, load)
    mj, speed = mujoco_rest_depth(fal, stance, load)
    assert speed < 1e-4, "MuJoCo body not at rest"
    assert tol["depth"][0] < casadi < tol["depth"][1] * (1.0 + load) ** (2.0 / 3.0)
    # within 1 % where the MuJoCo fit is within 0.3 %; at the stiff law's standing 2.3 mm the fit is 4 % low
    assert mj == pytest.approx(casadi, rel=0.01 if casadi > 0.004 else 0.03), (mj, casadi)


def test_each_view_stands_on_the_falisse_foot(calibrated) -> None:
    """Standing: 1 BW carried at rest with every sphere of both feet loaded, equally in both views."""
    fal, stance, tol = calibrated
    P = fal.parameters()
    view = fal.casadi_view()
    q = stance.copy()
    q[1] -= casadi_rest_depth(fal, stance)
    _f, grf_r, grf_l, _tau, depth, _pt = view.contact(q, np.zeros(view.nq))
    assert float(grf_r[1] + grf_l[1]) == pytest.approx(fal.weight, rel=1e-9)
    assert float(grf_r[1]) == pytest.approx(float(grf_l[1]), rel=1e-9)
    assert np.all(np.asarray(depth) > tol["depth"][0])
    # MuJoCo: the unrestrained rigid body (x and tilt free) comes to rest at the same sinkage
    locked = {name: float(stance[i]) for i, name in enumerate(P.coordinates) if name not in P.base_coordinates}
    mv = fal.mujoco_view(locked=locked)
    m, d = mv.model, mujoco.MjData(mv.model)
    d.qpos[:] = mv.q_to_qpos(stance)
    for _ in range(int(4.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert np.max(np.abs(d.qvel)) < 1e-4
    cf = mv.contact_forces(d)
    assert (cf["grf_r"][1] + cf["grf_l"][1]) / fal.weight == pytest.approx(1.0, rel=1e-3)
    gids = [mv.sphere_geoms[s.name] for s in P.spheres]
    mj_depth = np.array([m.geom_size[g][0] - d.geom_xpos[g][2] for g in gids])
    np.testing.assert_allclose(mj_depth, np.asarray(depth).ravel(), rtol=0.01 if np.min(depth) > 0.004 else 0.03)


def test_both_views_take_a_drop_alike(calibrated) -> None:
    """Damping: the flat-footed body dropped 5, 10, 20 mm (calibrated on these drops; README, "Contact models").

    Stated tolerance: RMS difference of the vertical-GRF curves <= 0.45 BW (0.70 with the stiff law, whose
    damping is raised above the least-RMS value to keep the body on the ground; measured 0.36-0.64); neither
    view bounces off (least GRF after the peak > 0.4 BW; MuJoCo > 0.35 with the stiff law, measured 0.40);
    MuJoCo's impact peak 65-100 % of the CasADi one (measured: 73-77 %, 80-94 % with the stiff law: MuJoCo's
    damping does not grow with the force as Hunt-Crossley's does)."""
    from paretogait_plugins.models.gait2d.contact_views import compare_drops

    fal, stance, tol = calibrated
    for fig in compare_drops(fal, stance, (0.005, 0.010, 0.020)):
        assert fig["rms"] <= tol["drop_rms"], fig
        assert fig["least_casadi"] > 0.4 and fig["least_mujoco"] > tol["least_mujoco"], fig
        assert 0.65 <= fig["peak_mujoco"] / fig["peak_casadi"] <= 1.0, fig


@pytest.mark.parametrize("push", [0.1, 0.2, 0.4])
def test_both_views_let_the_foot_slip_alike(calibrated, push: float) -> None:
    """Friction: the standing body pushed forward slips at the same speed in both views (within 10 %;
    measured 0.4-6 %), the MuJoCo elliptic cone's impratio calibrated at the standing sinkage."""
    from paretogait_plugins.models.gait2d.contact_views import casadi_slip_speed, mujoco_slip_speed

    fal, stance, _tol = calibrated
    casadi = casadi_slip_speed(fal, stance, push)
    assert 0.01 < casadi < 0.2
    assert mujoco_slip_speed(fal, stance, push) == pytest.approx(casadi, rel=0.10)


def test_the_default_mujoco_contact_is_the_stiffer_uncalibrated_one(gait2d) -> None:
    """Why the option exists: with the default contact the two views disagree at rest by a factor > 10."""
    model = Gait2D(body_mass=62.0, height=1.70)
    q0 = flat_stance(model)
    casadi, mj = casadi_rest_depth(model, q0), mujoco_rest_depth(model, q0)[0]
    assert casadi > 10 * mj


def test_calibrated_solref_scales_with_the_body(fal: Gait2D) -> None:
    """solref = (-k dmax^2, -b dmax), k = stiffness w (elliptic cone): one physical stiffness for any subject."""
    big = Gait2D(body_mass=90.0, height=1.90, contact="falisse2019")
    for model in (fal, big):
        mv = model.mujoco_view()
        m = mv.model
        mj = model.parameters().mujoco
        g = mv.sphere_geoms["s1_r"]
        w = m.body_invweight0[m.geom_bodyid[g], 0]
        c = w
        np.testing.assert_allclose(m.geom_solref[g], [-mj["stiffness"] * c * 0.052083**2, -mj["damping"] * c * 0.052083],
                                   rtol=1e-12)
        assert m.geom_priority[g] == 1
        assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and m.opt.impratio == pytest.approx(1.2161)
    assert fal.mujoco_view().model.geom_solref[0].tolist() == [0.02, 1.0]  # the floor keeps MuJoCo's default


def test_study_setting_reaches_the_model() -> None:
    from paretogait import load_study_file, paths
    from paretogait.runner import build_study

    built = build_study(load_study_file(paths.project_root() / "studies" / "walking_falisse_contact.toml"))
    assert built.model.contact == "falisse2019"
    assert [s.name for s in built.model.parameters().spheres][:2] == ["s1_r", "s5_r"]


@pytest.mark.parametrize("toes", [False, True])
def test_the_contact_model_keeps_the_model_contract(toes: bool) -> None:
    """Both views of the variant (with and without toes) pass the model-contract conformance checks."""
    from paretogait.testing.conformance import check_contract

    check_contract(Gait2D(contact="falisse2019", toes=toes))
