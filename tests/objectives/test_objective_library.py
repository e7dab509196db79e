"""The built-in objective library against hand-computed values.

Every objective is evaluated on synthetic trajectories whose integrals are
known in closed form: constant signals (the trapezoid rule is exact), signals
linear in time (exact for a linear integrand; for a squared linear signal the
composite trapezoid rule overshoots by exactly ``T h^2 / 12 * f''``, which the
expected values include).  The symbolic integrands (SX and MX) are compared
with independent NumPy formulas at single nodes.
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import pytest
from paretogait_plugins.objectives.activation_rate import ActivationRate
from paretogait_plugins.objectives.arm_activation import ArmActivation
from paretogait_plugins.objectives.cost_of_transport import CostOfTransport
from paretogait_plugins.objectives.foot_slip import FootSlip
from paretogait_plugins.objectives.joint_acceleration import JointAcceleration
from paretogait_plugins.objectives.metabolic_rate import MetabolicRate
from paretogait_plugins.objectives.muscle_effort import MuscleEffort, power_sum
from paretogait_plugins.objectives.passive_torque import PassiveTorque
from paretogait_plugins.objectives.soft_max_activation import SoftMaxActivation
from paretogait_plugins.objectives.torque_effort import TorqueEffort

from paretogait import registry
from paretogait.errors import ConfigError, InputError
from paretogait.interfaces import Model, Objective, SignalInfo
from paretogait.records import Trajectory

T = 0.5  # s, half a gait cycle
N = 26  # nodes
H = T / (N - 1)
D = 0.65  # m, 1.3 m/s
TIME = np.linspace(0.0, T, N)

MUSCLES = ("glut_max_r", "soleus_r", "tibant_r")
COORDS = ("pelvis_tilt", "pelvis_tx", "pelvis_ty", "hip_flexion_r", "knee_angle_r")


def linear(c0: Any, c1: Any) -> np.ndarray:
    """Channels ``c0_k + c1_k * t`` on TIME, shape (n_channels, N)."""
    c0 = np.asarray(c0, dtype=float)[:, None]
    c1 = np.asarray(c1, dtype=float)[:, None]
    return c0 + c1 * TIME[None, :]


def trapezoid_of_squares(c0: Any, c1: Any) -> float:
    """Composite trapezoid value of ``integral_0^T sum_k (c0_k + c1_k t)^2 dt`` on TIME."""
    c0, c1 = np.asarray(c0, dtype=float), np.asarray(c1, dtype=float)
    exact = c0**2 * T + c0 * c1 * T**2 + c1**2 * T**3 / 3
    overshoot = T * H**2 / 12 * (2 * c1**2)
    return float(np.sum(exact + overshoot))


def trajectory(signals: dict[str, np.ndarray], labels: dict[str, tuple[str, ...]] | None = None,
               distance: float = D) -> Trajectory:
    return Trajectory(time=TIME, signals=signals, distance=distance, labels=labels or {})


class FakeModel(Model):
    """A model that only lists signals (and optionally a body mass)."""

    plugin_name = "fake"

    def __init__(
        self, *, provides: dict[str, tuple[str, ...]], body_mass: float | None = None
    ) -> None:
        self.provides = provides
        self.body_mass = body_mass

    def _signals(self) -> dict[str, SignalInfo]:
        return {n: SignalInfo(n, "", labels) for n, labels in self.provides.items()}


# ------------------------------------------------------------------ the table
@dataclass
class Case:
    """One objective configuration with a synthetic signal and a NumPy integrand."""

    id: str
    make: Callable[[], Objective]
    signal: str
    data: np.ndarray
    labels: tuple[str, ...]
    numpy_integrand: Callable[[np.ndarray], float]
    extra: dict[str, Any] = field(default_factory=dict)


A_DATA = linear([0.2, 0.5, 0.9], [0.4, -0.6, 0.1])
EDOT = linear([60.0, 150.0, 40.0], [20.0, -30.0, 80.0])
#: Per-coordinate acceleration scales (one for every coordinate of COORDS, pelvis_ty's unused
#: when it is excluded).
ACC_SCALE = {"pelvis_tilt": 20.0, "pelvis_tx": 19.0, "pelvis_ty": 17.0, "hip_flexion_r": 200.0,
             "knee_angle_r": 500.0}
QDDOT = linear([3.0, -1.0, 2.0, -5.0, 8.0], [-4.0, 2.0, 1.0, 6.0, -10.0])

CASES = [
    Case("soft_max_activation", SoftMaxActivation, "a", A_DATA, MUSCLES,
         lambda x: float(np.sum(np.abs(x) ** 100))),
    Case("soft_max_activation_p7", lambda: SoftMaxActivation(exponent=7.0), "a", A_DATA, MUSCLES,
         lambda x: float(np.sum(np.abs(x) ** 7))),
    Case("muscle_effort", MuscleEffort, "a", A_DATA, MUSCLES, lambda x: float(np.sum(x**2))),
    Case("muscle_effort_subset_p3",
         lambda: MuscleEffort(exponent=3.0, muscles=["tibant_r", "glut_max_r"]), "a", A_DATA,
         MUSCLES, lambda x: float(np.abs(x[2]) ** 3 + np.abs(x[0]) ** 3)),
    Case("arm_activation", ArmActivation, "a_arms", linear([0.3, -0.4], [0.2, 0.5]),
         ("shoulder_r", "shoulder_l"), lambda x: float(np.sum(x**2))),
    Case("activation_rate", ActivationRate, "adot", linear([2.0, -1.0, 0.5], [-3.0, 4.0, 1.0]),
         MUSCLES, lambda x: float(np.sum(x**2))),
    Case("metabolic_rate", MetabolicRate, "edot", EDOT, MUSCLES, lambda x: float(np.sum(x**2))),
    Case("metabolic_rate_total", lambda: MetabolicRate(aggregate="total"), "edot", EDOT, MUSCLES,
         lambda x: float(np.sum(x) ** 2)),
    Case("metabolic_rate_p3", lambda: MetabolicRate(exponent=3.0), "edot",
         linear([-20.0, 10.0], [5.0, 3.0]), ("a", "b"), lambda x: float(np.sum(np.abs(x) ** 3))),
    Case("joint_acceleration", JointAcceleration, "qddot", QDDOT, COORDS,
         lambda x: float(np.sum(x**2))),
    Case("joint_acceleration_no_translations",
         lambda: JointAcceleration(exclude=["pelvis_tx", "pelvis_ty"]), "qddot", QDDOT, COORDS,
         lambda x: float(x[0] ** 2 + x[3] ** 2 + x[4] ** 2)),
    Case("joint_acceleration_scaled",
         lambda: JointAcceleration(exclude=["pelvis_ty"], scale=ACC_SCALE), "qddot", QDDOT, COORDS,
         lambda x: float((x[0] / 20.0) ** 2 + (x[1] / 19.0) ** 2 + (x[3] / 200.0) ** 2
                         + (x[4] / 500.0) ** 2)),
    Case("passive_torque", PassiveTorque, "tau_passive", linear([10.0, -25.0], [-40.0, 60.0]),
         ("hip_r", "knee_r"), lambda x: float(np.sum(x**2))),
    Case("passive_torque_no_mtp", lambda: PassiveTorque(exclude=["mtp_r"]), "tau_passive",
         linear([10.0, -25.0, 7.0], [-40.0, 60.0, 3.0]), ("hip_r", "knee_r", "mtp_r"),
         lambda x: float(x[0] ** 2 + x[1] ** 2)),
    Case("torque_effort", TorqueEffort, "a_torque", linear([0.1, -0.7, 0.3], [0.8, 0.4, -1.2]),
         ("mtp_r", "mtp_l", "lumbar"), lambda x: float(np.sum(x**2))),
    Case("cost_of_transport", lambda: CostOfTransport(body_mass=62.0), "edot", EDOT, MUSCLES,
         lambda x: float(np.sum(x) / 62.0)),
    Case("foot_slip", FootSlip, "slip_power", linear([30.0], [-20.0]), ("total",), lambda x: float(np.sum(x))),
]


def _bound(case: Case) -> Objective:
    obj = case.make()
    if hasattr(obj, "bind") and not isinstance(obj, CostOfTransport):
        obj.bind({case.signal: case.labels})
    return obj


# ------------------------------------------------------ hand-computed values
def test_soft_max_activation_constant() -> None:
    a = np.array([0.2, 0.5, 0.9])
    traj = trajectory({"a": linear(a, [0, 0, 0])})
    expected = T / D * float(np.sum(a**100))
    assert SoftMaxActivation().evaluate(traj) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(T / D * 0.9**100, rel=1e-9)  # the max dominates


@pytest.mark.parametrize("p", [1.5, 2.0, 3.0, 4.0, 100.0])
def test_exponent_changes_value_as_formula_says(p: float) -> None:
    a = np.array([0.2, 0.5, 0.9])
    traj = trajectory({"a": linear(a, [0, 0, 0])}, labels={"a": MUSCLES})
    expected = T / D * float(np.sum(a**p))
    assert MuscleEffort(exponent=p).evaluate(traj) == pytest.approx(expected, rel=1e-12)
    assert SoftMaxActivation(exponent=p).evaluate(traj) == pytest.approx(expected, rel=1e-12)
    sub = MuscleEffort(exponent=p, muscles=["soleus_r"]).evaluate(traj)
    assert sub == pytest.approx(T / D * 0.5**p, rel=1e-12)


def test_exponent_ratio_single_channel() -> None:
    traj = trajectory({"a": np.full((1, N), 0.5)})
    j2 = MuscleEffort(exponent=2.0).evaluate(traj)
    j3 = MuscleEffort(exponent=3.0).evaluate(traj)
    assert j3 / j2 == pytest.approx(0.5)


def test_muscle_effort_linear_in_time() -> None:
    c0, c1 = [0.2, 0.5, 0.9], [0.4, -0.6, 0.1]
    traj = trajectory({"a": linear(c0, c1)}, labels={"a": MUSCLES})
    expected = trapezoid_of_squares(c0, c1) / D
    assert MuscleEffort().evaluate(traj) == pytest.approx(expected, rel=1e-12)
    sub = MuscleEffort(muscles=["tibant_r", "glut_max_r"]).evaluate(traj)
    expected = trapezoid_of_squares([0.9, 0.2], [0.1, 0.4]) / D
    assert sub == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("cls", "signal"),
    [(ArmActivation, "a_arms"), (ActivationRate, "adot"), (PassiveTorque, "tau_passive"),
     (TorqueEffort, "a_torque"), (JointAcceleration, "qddot"), (MetabolicRate, "edot")],
)
def test_sum_of_squares_linear_in_time(cls: type[Objective], signal: str) -> None:
    c0, c1 = [1.5, -0.25, 3.0], [-2.0, 0.75, 4.0]
    expected = trapezoid_of_squares(c0, c1) / D
    value = cls().evaluate(trajectory({signal: linear(c0, c1)}))
    assert value == pytest.approx(expected, rel=1e-12)
    # per distance: twice the distance, half the value
    twice = cls().evaluate(trajectory({signal: linear(c0, c1)}, distance=2 * D))
    assert twice == pytest.approx(expected / 2, rel=1e-12)


def test_metabolic_rate_per_muscle_and_total() -> None:
    edot = np.array([50.0, 120.0, 30.0])
    traj = trajectory({"edot": linear(edot, [0, 0, 0])})
    per_muscle = MetabolicRate().evaluate(traj)
    total = MetabolicRate(aggregate="total").evaluate(traj)
    assert per_muscle == pytest.approx(T / D * (50**2 + 120**2 + 30**2), rel=1e-12)
    assert total == pytest.approx(T / D * 200.0**2, rel=1e-12)
    # linear in time, total: (sum c0 + sum c1 t)^2
    traj = trajectory({"edot": EDOT})
    expected = trapezoid_of_squares([250.0], [70.0]) / D
    assert MetabolicRate(aggregate="total").evaluate(traj) == pytest.approx(expected, rel=1e-12)


def test_joint_acceleration_exclude_translations() -> None:
    c0, c1 = [3.0, -1.0, 2.0, -5.0, 8.0], [-4.0, 2.0, 1.0, 6.0, -10.0]
    traj = trajectory({"qddot": linear(c0, c1)}, labels={"qddot": COORDS})
    rot = JointAcceleration(exclude=["pelvis_tx", "pelvis_ty"]).evaluate(traj)
    expected = trapezoid_of_squares([3.0, -5.0, 8.0], [-4.0, 6.0, -10.0]) / D
    assert rot == pytest.approx(expected, rel=1e-12)
    assert JointAcceleration().evaluate(traj) > rot


def test_joint_acceleration_scales_divide_each_coordinate() -> None:
    """Each coordinate's acceleration is divided by its own scale, bound by label, not by position."""
    c0, c1 = [3.0, -1.0, 2.0, -5.0, 8.0], [-4.0, 2.0, 1.0, 6.0, -10.0]
    traj = trajectory({"qddot": linear(c0, c1)}, labels={"qddot": COORDS})
    s = [ACC_SCALE[c] for c in COORDS]
    expected = trapezoid_of_squares([a / k for a, k in zip(c0, s)], [b / k for b, k in zip(c1, s)]) / D
    obj = JointAcceleration(scale=ACC_SCALE)
    assert obj.evaluate(traj) == pytest.approx(expected, rel=1e-12)
    assert obj.unit == "s/m" and JointAcceleration().unit == "1/(s^3 m)"
    # the same rows in another order: the scales follow the labels
    order = [4, 2, 0, 3, 1]
    shuffled = trajectory({"qddot": linear([c0[i] for i in order], [c1[i] for i in order])},
                          labels={"qddot": tuple(COORDS[i] for i in order)})
    assert obj.evaluate(shuffled) == pytest.approx(expected, rel=1e-12)
    # a uniform scale is the unscaled value over its square
    uniform = JointAcceleration(scale=dict.fromkeys(COORDS, 50.0))
    assert uniform.evaluate(traj) == pytest.approx(JointAcceleration().evaluate(traj) / 2500.0, rel=1e-12)


def test_joint_acceleration_scale_errors_and_pickle() -> None:
    with pytest.raises(InputError, match="scale has no entry for knee_angle_r"):
        JointAcceleration(scale={c: 1.0 for c in COORDS if c != "knee_angle_r"}).bind({"qddot": COORDS})
    with pytest.raises(InputError, match="scale names coordinates the model does not have: knee_r"):
        JointAcceleration(scale={**ACC_SCALE, "knee_r": 1.0}).bind({"qddot": COORDS})
    # an excluded coordinate needs no scale
    JointAcceleration(exclude=["knee_angle_r"],
                      scale={c: 1.0 for c in COORDS if c != "knee_angle_r"}).bind({"qddot": COORDS})
    for bad in (0.0, -5.0, math.nan, math.inf):
        with pytest.raises(ConfigError, match=r"^o\.scale"):
            registry.create("objectives", "joint_acceleration", {"scale": {"knee_angle_r": bad}}, where="o")
    obj = JointAcceleration(scale=ACC_SCALE)
    obj.bind({"qddot": COORDS})
    clone = pickle.loads(pickle.dumps(obj))
    x = ca.MX.sym("q", 5)
    f = ca.Function("f", [x], [clone.integrand({"qddot": x})])
    assert float(f([20.0, 0.0, 0.0, 0.0, 1000.0])) == pytest.approx(1.0 + 4.0)
    assert clone.get_params() == {"exclude": None, "scale": ACC_SCALE}


def test_cost_of_transport_unit_and_falisse_range() -> None:
    # 270 W whole-body for 62 kg at 1.3 m/s: 3.35 J/(kg m), Falisse 2019's measured value
    traj = trajectory({"edot": linear([200.0, 70.0], [0.0, 0.0])})
    cot = CostOfTransport(body_mass=62.0).evaluate(traj)
    assert cot == pytest.approx(270.0 / (62.0 * 1.3), rel=1e-12)
    assert round(cot, 2) == 3.35
    assert CostOfTransport.unit == "J/(kg m)"
    # linear in time: the trapezoid rule is exact
    traj = trajectory({"edot": EDOT})
    energy = 250.0 * T + 70.0 * T**2 / 2  # J
    value = CostOfTransport(body_mass=62.0).evaluate(traj)
    assert value == pytest.approx(energy / (62.0 * D), rel=1e-12)
    assert CostOfTransport(body_mass=31.0).evaluate(traj) == pytest.approx(2 * energy / (62.0 * D))


def test_cost_of_transport_mass_from_model() -> None:
    traj = trajectory({"edot": EDOT})
    obj = CostOfTransport()
    with pytest.raises(InputError, match="body mass"):
        obj.evaluate(traj)
    obj.check_model(FakeModel(provides={"edot": MUSCLES}, body_mass=62.0))
    assert obj.mass() == 62.0
    assert obj.evaluate(traj) == pytest.approx(CostOfTransport(body_mass=62.0).evaluate(traj))
    # survives pickling (a worker process has no model to ask)
    clone = pickle.loads(pickle.dumps(obj))
    assert clone.evaluate(traj) == pytest.approx(obj.evaluate(traj))
    with pytest.raises(InputError, match="has no body_mass"):
        CostOfTransport().check_model(FakeModel(provides={"edot": MUSCLES}))
    with pytest.raises(InputError, match="must be > 0"):
        CostOfTransport().check_model(FakeModel(provides={"edot": MUSCLES}, body_mass=-3.0))
    # an explicit body_mass wins over the model's
    explicit = CostOfTransport(body_mass=31.0)
    explicit.check_model(FakeModel(provides={"edot": MUSCLES}, body_mass=62.0))
    assert explicit.mass() == 31.0


# ------------------------------------------- symbolic integrands, SX and MX
@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
@pytest.mark.parametrize("sym", [ca.SX, ca.MX], ids=["SX", "MX"])
def test_symbolic_integrand_matches_numpy(case: Case, sym: Any) -> None:
    obj = _bound(case)
    x = sym.sym(case.signal, case.data.shape[0])
    expr = obj.integrand({case.signal: x})
    assert expr.shape == (1, 1)
    f = ca.Function("f", [x], [expr])
    for k in (0, N // 2, N - 1):
        node = case.data[:, k]
        assert float(f(node)) == pytest.approx(case.numpy_integrand(node), rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_evaluate_matches_trapezoid_of_numpy_integrand(case: Case) -> None:
    values = np.array([case.numpy_integrand(case.data[:, k]) for k in range(N)])
    expected = float(np.sum((values[1:] + values[:-1]) / 2 * np.diff(TIME))) / D
    traj = trajectory({case.signal: case.data}, labels={case.signal: case.labels})
    assert case.make().evaluate(traj) == pytest.approx(expected, rel=1e-12)


# ------------------------------------------------------------ missing signals
@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_missing_signal_in_trajectory(case: Case) -> None:
    traj = trajectory({"q": np.zeros((2, N))})
    with pytest.raises(InputError, match=f"'{case.signal}'"):
        case.make().evaluate(traj)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_check_model_without_signal(case: Case) -> None:
    model = FakeModel(provides={"q": ("hip",)}, body_mass=70.0)
    with pytest.raises(InputError, match=f"needs signal '{case.signal}'"):
        case.make().check_model(model)
    # and with the signal it passes (and binds labels / mass)
    ok = FakeModel(provides={case.signal: case.labels}, body_mass=70.0)
    case.make().check_model(ok)


def test_missing_signal_names_plugin() -> None:
    obj = ArmActivation()
    obj.plugin_name = "my_arms"  # as registry.create would set it
    with pytest.raises(InputError, match="my_arms.*'a_arms'"):
        obj.evaluate(trajectory({"a": np.zeros((1, N))}))


# ------------------------------------------------------------ label binding
def test_label_selection_needs_binding_and_labels() -> None:
    obj = MuscleEffort(muscles=["soleus_r"])
    with pytest.raises(InputError, match="must be bound first"):
        obj.integrand({"a": ca.SX.sym("a", 3)})
    with pytest.raises(InputError, match="no labels for signal 'a'"):
        obj.evaluate(trajectory({"a": A_DATA}))
    # bound to a model with as many channels: a label-less trajectory is read in model order
    obj.check_model(FakeModel(provides={"a": MUSCLES}))
    value = obj.evaluate(trajectory({"a": A_DATA}))
    assert value == pytest.approx(trapezoid_of_squares([0.5], [-0.6]) / D, rel=1e-12)
    with pytest.raises(InputError, match="no labels for signal 'a'"):
        obj.evaluate(trajectory({"a": A_DATA[:2]}))  # not the model's channels
    with pytest.raises(InputError, match="bound to 3 channels"):
        obj.integrand({"a": ca.MX.sym("a", 2)})


def test_trajectory_labels_override_model_order() -> None:
    obj = MuscleEffort(muscles=["soleus_r"])
    obj.check_model(FakeModel(provides={"a": MUSCLES}))
    reordered = ("soleus_r", "glut_max_r", "tibant_r")
    traj = trajectory({"a": A_DATA}, labels={"a": reordered})
    # soleus_r is now row 0 of the trajectory
    assert obj.evaluate(traj) == pytest.approx(trapezoid_of_squares([0.2], [0.4]) / D, rel=1e-12)
    # and back in the model's order, on the same object (its cached integrand is rebuilt)
    traj = trajectory({"a": A_DATA}, labels={"a": MUSCLES})
    assert obj.evaluate(traj) == pytest.approx(trapezoid_of_squares([0.5], [-0.6]) / D, rel=1e-12)


def test_unknown_label_is_named_with_suggestion() -> None:
    obj = MuscleEffort(muscles=["solues_r"])
    with pytest.raises(InputError, match="no channel 'solues_r'; did you mean 'soleus_r'"):
        obj.check_model(FakeModel(provides={"a": MUSCLES}))
    with pytest.raises(InputError, match="pelvis_tz"):
        JointAcceleration(exclude=["pelvis_tz"]).bind({"qddot": COORDS})
    with pytest.raises(InputError, match="leaves no coordinates"):
        JointAcceleration(exclude=list(COORDS)).bind({"qddot": COORDS})
    with pytest.raises(InputError, match="'tau_passive' has no channel 'mtp'"):
        PassiveTorque(exclude=["mtp"]).bind({"tau_passive": ("hip_r", "mtp_r")})
    with pytest.raises(InputError, match="listed twice"):
        MuscleEffort(muscles=["soleus_r", "soleus_r"]).bind({"a": MUSCLES})


def test_binding_accepts_signal_infos_and_survives_pickle() -> None:
    obj = MuscleEffort(muscles=["tibant_r"], exponent=3.0)
    obj.bind(FakeModel(provides={"a": MUSCLES}).signals())
    clone = pickle.loads(pickle.dumps(obj))
    x = ca.MX.sym("a", 3)
    f = ca.Function("f", [x], [clone.integrand({"a": x})])
    assert float(f([0.1, 0.2, 0.5])) == pytest.approx(0.125)


# ------------------------------------------------------------- parameters
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "2", True])
def test_bad_exponent_rejected(bad: Any) -> None:
    """The constraint is declared in the signature and checked by the settings validation."""
    for name in ("muscle_effort", "soft_max_activation", "metabolic_rate"):
        with pytest.raises(ConfigError, match=r"^o\.exponent: "):
            registry.create("objectives", name, {"exponent": bad}, where="o")


def test_bad_settings_rejected() -> None:
    with pytest.raises(ConfigError, match=r"^o\.aggregate: .*'per_muscle' or 'total'"):
        registry.create("objectives", "metabolic_rate", {"aggregate": "sum"}, where="o")
    for bad in (0.0, -62.0, math.nan):
        with pytest.raises(ConfigError, match=r"^o\.body_mass: must be"):
            registry.create("objectives", "cost_of_transport", {"body_mass": bad}, where="o")


def test_get_params_roundtrip() -> None:
    obj = MuscleEffort(exponent=3.0, muscles=["soleus_r"])
    assert obj.get_params() == {"exponent": 3.0, "muscles": ["soleus_r"]}
    assert type(obj)(**obj.get_params()).get_params() == obj.get_params()
    assert SoftMaxActivation().get_params() == {"exponent": 100.0, "muscles": None}
    assert MetabolicRate().get_params() == {"aggregate": "per_muscle", "exponent": 2.0}
    assert CostOfTransport().get_params() == {"body_mass": None}
    assert JointAcceleration().get_params() == {"exclude": None, "scale": None}
    assert PassiveTorque(exclude=["mtp_r"]).get_params() == {"exclude": ["mtp_r"]}
    assert ArmActivation().get_params() == {}


def test_power_sum_even_and_odd() -> None:
    x = ca.SX.sym("x", 2)
    for p, expected in [(2, 13.0), (4, 97.0), (3, 35.0), (2.5, 2.0**2.5 + 3.0**2.5)]:
        f = ca.Function("f", [x], [power_sum(x, p)])
        assert float(f([-2.0, 3.0])) == pytest.approx(expected)


# --------------------------------------------------------------- registry
REGISTERED = {
    "soft_max_activation": SoftMaxActivation,
    "arm_activation": ArmActivation,
    "activation_rate": ActivationRate,
    "metabolic_rate": MetabolicRate,
    "muscle_effort": MuscleEffort,
    "joint_acceleration": JointAcceleration,
    "passive_torque": PassiveTorque,
    "torque_effort": TorqueEffort,
    "cost_of_transport": CostOfTransport,
}


@pytest.mark.parametrize("name", sorted(REGISTERED))
def test_registered_under_entry_point_name(name: str) -> None:
    cls = registry.get("objectives", name)
    assert cls is REGISTERED[name]
    assert cls.plugin_name == name
    assert cls.kind == "integral" and cls.per_distance and cls.unit
    assert cls().required_signals()


def test_registry_create_validates_settings() -> None:
    obj = registry.create("objectives", "muscle_effort", {"exponent": 3, "muscles": ["soleus_r"]})
    assert isinstance(obj, MuscleEffort) and obj.exponent == 3.0
    with pytest.raises(ConfigError, match="unknown setting"):
        registry.create("objectives", "muscle_effort", {"exponnent": 3})
    with pytest.raises(ConfigError, match="aggregate"):
        registry.create("objectives", "metabolic_rate", {"aggregate": "sum"})
    with pytest.raises(ConfigError, match="must be > 0"):
        registry.create("objectives", "soft_max_activation", {"exponent": -1.0})


def test_objectives_do_not_mutate_signals() -> None:
    s: Mapping[str, Any] = {"a": ca.SX.sym("a", 3), "edot": ca.SX.sym("e", 3)}
    before = dict(s)
    for case in CASES:
        if case.signal in s and s[case.signal].shape[0] == case.data.shape[0]:
            _bound(case).integrand(s)
    assert dict(s) == before
