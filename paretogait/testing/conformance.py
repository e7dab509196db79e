"""Conformance suites: the checks every plugin of a family must pass.

They run over every registered plugin of paretogait (``tests/test_conformance.py``)
and a third-party package gets them for free::

    import pytest
    from paretogait.testing.conformance import ObjectiveContract

    class TestMyObjective(ObjectiveContract):
        @pytest.fixture
        def plugin_cls(self):
            from my_package import MyObjective
            return MyObjective

Each suite is a pytest test class that needs one fixture, ``plugin_cls``;
instances are built with ``plugin_cls.example_params()``.
"""

from __future__ import annotations

import inspect
import pickle
from typing import Any

import numpy as np
import pytest

from paretogait import registry
from paretogait.errors import InputError
from paretogait.interfaces import (
    FAMILIES,
    ForwardStep,
    ForwardView,
    GaitModel,
    Metric,
    MirrorMap,
    Model,
    Normalization,
    Objective,
    Plugin,
    Problem,
    Scalarization,
    Search,
    SignalInfo,
    Solver,
    check_casadi_view,
    check_forward_step,
)
from paretogait.records import Trajectory

__all__ = [
    "MetricContract",
    "ModelContract",
    "ObjectiveContract",
    "PluginContract",
    "ScalarizationContract",
    "SearchContract",
    "SolverContract",
    "check_contract",
]


#: Signals every :class:`GaitModel` provides (the solvers read them by name).
GAIT_SIGNALS = ("q", "qdot", "a", "e", "a_torque", "e_torque", "F_muscle", "lMtilde", "tau", "com")


def check_contract(model: GaitModel, *, seed: int = 0, rtol: float = 1e-9) -> None:
    """Assert that ``model`` fulfils the solvers' model contract (:mod:`paretogait.interfaces`).

    The layout's invariants; its signals (sizes, contact channels); the mirror map a
    signed-permutation involution; the CasADi view's named Functions; and, with the
    ``mujoco`` capability, the forward view: its address maps, its coordinate maps
    round-trip, and its compiled forward step (forces, fibre lengths, activation rate,
    muscle-state step) equals the CasADi view at random states (relative ``rtol``); the
    extra muscle states: the explicit ``muscle_state_dynamics`` solves the implicit
    ``muscle_state_residual``, and ``muscle_state_step`` tends to it as ``dt -> 0``.
    """
    lay = model.layout()
    lay.check()
    sig = model.signals()
    sizes = {"q": lay.nq, "qdot": lay.nq, "tau": lay.nq, "a": lay.nm, "e": lay.nm, "F_muscle": lay.nm,
             "lMtilde": lay.nm, "a_torque": lay.na, "e_torque": lay.na, "com": 2}
    for name in GAIT_SIGNALS:
        assert name in sig, f"a gait model provides signal {name!r}"
        assert sig[name].size == sizes[name], (name, sig[name].size, sizes[name])
    assert sig["q"].labels == tuple(lay.coordinate_names)
    assert sig["a"].labels == tuple(lay.muscles)
    assert len(lay.sides) == 2, "the gait solvers need two sides"
    for side in lay.sides:
        assert sig[side.contact].labels == tuple(lay.contact_channels), side.contact
    mir = model.mirror
    assert isinstance(mir, MirrorMap)
    for name, n in (("q", lay.nq), ("a", lay.nm), ("a_torque", lay.na), ("s", lay.ns), ("sdot", lay.ns)):
        P = np.asarray(mir.matrix(name))
        assert P.shape == (n, n)
        np.testing.assert_array_equal(P @ P, np.eye(n), err_msg=f"mirror of {name!r} is not an involution")
        assert np.all(np.abs(P).sum(axis=1) == 1), f"mirror of {name!r} is not a signed permutation"
    assert {mir.swap_name(s.contact) for s in lay.sides} == {s.contact for s in lay.sides}
    if "casadi" not in model.capabilities:
        return
    view = model.casadi_view()
    check_casadi_view(view, lay)
    if "mujoco" not in model.capabilities:
        return
    fv = model.forward_view()
    assert isinstance(fv, ForwardView)
    for name in ("qpos_address", "qvel_address"):
        assert np.asarray(getattr(fv, name)).shape == (lay.nq,), name
    assert np.asarray(fv.foot_bodies).shape == (len(lay.sides),)
    assert np.asarray(fv.contact_sensors).shape == (len(lay.sides),)
    assert np.asarray(fv.contact_geom_side).shape == (fv.model.ngeom,)
    fns = view.functions
    step = fv.forward_step()
    assert isinstance(step, ForwardStep)
    check_forward_step(step)
    assert model.forward_step() is step, "the model's forward step is its forward view's"
    import mujoco

    data = mujoco.MjData(fv.model)
    rng = np.random.default_rng(seed)
    lo, hi = lay.bounds()
    for _ in range(5):
        q = rng.uniform(np.maximum(lo, -0.5), np.minimum(hi, 0.5))
        qd = rng.uniform(-2.0, 2.0, lay.nq)
        a = rng.uniform(0.01, 1.0, lay.nm)
        e = rng.uniform(0.0, 1.0, lay.nm)
        s = np.asarray(fns["muscle_state_initial"](q=q, qdot=qd, a=a)["s"]).ravel()
        s = s * rng.uniform(0.8, 1.2, lay.ns)  # off the equilibrium: the states' rates are not 0
        sdot = np.asarray(fns["muscle_state_dynamics"](q=q, qdot=qd, a=a, s=s)["sdot"]).ravel()
        res = np.asarray(fns["muscle_state_residual"](q=q, qdot=qd, a=a, s=s, sdot=sdot)["residual"]).ravel()
        np.testing.assert_allclose(res, 0.0, atol=1e-9, err_msg="explicit muscle-state dynamics vs implicit residual")
        small = np.asarray(fns["muscle_state_step"](q=q, qdot=qd, a=a, s=s, dt=1e-9)["sdot"]).ravel()
        np.testing.assert_allclose(small, sdot, rtol=1e-5, atol=1e-6, err_msg="muscle_state_step as dt -> 0")
        # what MuJoCo itself applies (joint springs and dampers it integrates, e.g. the
        # toes variant's MTP joint): with the forward step's forces it makes the CasADi
        # view's joint torques, so no passive term is missing or counted twice
        data.qpos[:], data.qvel[:] = fv.q_to_qpos(q), fv.qdot_to_qvel(qd)
        mujoco.mj_forward(fv.model, data)
        passive = fv.qvel_to_qdot(data.qfrc_passive)
        np.testing.assert_allclose(fv.qpos_to_q(fv.q_to_qpos(q)), q, rtol=0, atol=0)
        np.testing.assert_allclose(fv.qvel_to_qdot(fv.qdot_to_qvel(qd)), qd, rtol=0, atol=0)
        tau = np.asarray(fns["joint_torques"](q=q, qdot=qd, a=a, a_torque=np.zeros(lay.na), s=s)["tau"]).ravel()
        mf = fns["muscle_forces"](q=q, qdot=qd, a=a, s=s, sdot=sdot)
        F, lM = np.asarray(mf["F"]).ravel(), np.asarray(mf["lMtilde"]).ravel()
        adot = np.asarray(fns["activation_dynamics"](e=e, a=a)["adot"]).ravel()
        got = step.forces(q=q, qdot=qd, a=a, s=s)
        scale = max(1.0, float(np.abs(tau).max()))
        np.testing.assert_allclose(got["tau_applied"] + passive, tau, rtol=rtol, atol=rtol * scale,
                                   err_msg="forward step tau_applied + MuJoCo's passive forces")
        np.testing.assert_allclose(got["F"], F, rtol=rtol, atol=rtol * max(1.0, float(np.abs(F).max())),
                                   err_msg="forward step F")
        np.testing.assert_allclose(got["lMtilde"], lM, rtol=rtol, atol=rtol, err_msg="forward step lMtilde")
        np.testing.assert_allclose(step.activation(e=e, a=a)["adot"], adot, rtol=rtol,
                                   atol=rtol * max(1.0, float(np.abs(adot).max())), err_msg="forward step adot")
        dt = float(fv.model.opt.timestep)
        sd = np.asarray(fns["muscle_state_step"](q=q, qdot=qd, a=a, s=s, dt=dt)["sdot"]).ravel()
        np.testing.assert_allclose(step.muscle_state(q=q, qdot=qd, a=a, s=s, dt=dt)["sdot"], sd, rtol=rtol,
                                   atol=rtol * max(1.0, float(np.abs(sd).max(initial=0.0))),
                                   err_msg="forward step muscle_state")


class PluginContract:
    """Checks common to every family."""

    family: str = ""

    @pytest.fixture
    def plugin(self, plugin_cls: type[Plugin]) -> Plugin:
        return plugin_cls(**plugin_cls.example_params())

    def test_passes_registry_checks(self, plugin_cls: type[Plugin]) -> None:
        registry.check_plugin_class(self.family, plugin_cls.__name__, plugin_cls)
        assert FAMILIES[self.family]

    def test_constructor_is_keyword_only(self, plugin_cls: type[Plugin]) -> None:
        sig = inspect.signature(plugin_cls.__init__)
        for p in list(sig.parameters.values())[1:]:
            assert p.kind is p.KEYWORD_ONLY, (
                f"{plugin_cls.__name__}.__init__ parameter {p.name!r} must be keyword-only"
            )

    def test_settings_are_stored_under_their_names(self, plugin: Plugin) -> None:
        params = plugin.get_params()
        assert set(params) == set(plugin.param_names())
        clone = type(plugin)(**params)
        assert clone.get_params() == params

    def test_constructor_builds_nothing(self, plugin: Plugin) -> None:
        built = [k for k in vars(plugin) if k.endswith("_")]
        assert not built, f"constructor built state {built}; build lazily instead"

    def test_pickles(self, plugin: Plugin) -> None:
        clone = pickle.loads(pickle.dumps(plugin))
        assert type(clone) is type(plugin)
        assert repr(clone.get_params()) == repr(plugin.get_params())


class ModelContract(PluginContract):
    family = "models"

    def test_signals_are_consistent(self, plugin: Model) -> None:
        sig = plugin.signals()
        assert sig, "a model provides at least one signal"
        for name, info in sig.items():
            assert isinstance(info, SignalInfo)
            assert info.name == name
            assert info.size >= 1
            assert len(set(info.labels)) == info.size, f"signal {name!r} has repeated labels"

    def test_capabilities_declared(self, plugin: Model) -> None:
        assert isinstance(type(plugin).capabilities, frozenset)
        assert all(isinstance(c, str) for c in type(plugin).capabilities)

    def test_gait_model_contract(self, plugin: Model) -> None:
        if not isinstance(plugin, GaitModel):
            pytest.skip("not a GaitModel: the solvers' model contract does not apply")
        check_contract(plugin)

    def test_reference_maps_point_at_signals(self, plugin: Model) -> None:
        sig = plugin.signals()
        for quantity, ref in plugin.reference_maps().items():
            assert ref.quantity == quantity
            assert ref.signal in sig, (quantity, ref.signal)
            assert ref.channel in sig[ref.signal].labels, (quantity, ref.channel)
            assert np.isfinite(ref.scale) and ref.scale != 0


def _random_signals(names: tuple[str, ...], n_nodes: int, size: int = 3,
                    seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {n: rng.uniform(0.05, 0.95, size=(size, n_nodes)) for n in names}


class ObjectiveContract(PluginContract):
    family = "objectives"

    def test_declares_kind_and_signals(self, plugin: Objective) -> None:
        assert type(plugin).kind in ("integral", "terminal")
        names = plugin.required_signals()
        assert isinstance(names, tuple) and names
        assert all(isinstance(n, str) for n in names)

    def _sizes(self, plugin: Objective) -> int:
        # terminal toy objectives fix their own size through their settings
        anchor = getattr(plugin, "anchor", None)
        return len(anchor) if anchor is not None else 3

    def test_symbolic_equals_numeric(self, plugin: Objective) -> None:
        import casadi as ca

        size = self._sizes(plugin)
        names = plugin.required_signals()
        data = _random_signals(names, 11, size)
        traj = Trajectory(time=np.linspace(0, 0.5, 11), signals=data, distance=0.7)
        value = plugin.evaluate(traj)
        assert np.isfinite(value)
        for sym in (ca.SX, ca.MX):
            syms = {n: sym.sym(n, size) for n in names}
            f = ca.Function("f", [syms[n] for n in names], [plugin.integrand(syms)])
            node = [d[:, -1] for d in data.values()]
            numeric = float(f(*node))
            assert np.isfinite(numeric)
            if type(plugin).kind == "terminal":
                assert numeric == pytest.approx(value, rel=1e-12, abs=1e-12)

    def test_missing_signal_is_named(self, plugin: Objective) -> None:
        traj = Trajectory(time=np.linspace(0, 1, 3), signals={}, distance=1.0)
        with pytest.raises(InputError, match=plugin.required_signals()[0]):
            plugin.evaluate(traj)


class ScalarizationContract(PluginContract):
    family = "scalarizations"

    def _value(self, plugin: Scalarization, Jn: np.ndarray, w: np.ndarray) -> float:
        return plugin.value(Jn, w)

    def test_monotone_in_every_weighted_objective(self, plugin: Scalarization) -> None:
        rng = np.random.default_rng(1)
        for _ in range(20):
            w = rng.dirichlet(np.ones(3))
            Jn = rng.uniform(0, 1, 3)
            base = self._value(plugin, Jn, w)
            for j in range(3):
                worse = Jn.copy()
                worse[j] += 0.5
                assert self._value(plugin, worse, w) >= base - 1e-12

    def test_constraints_hold_at_the_epigraph_optimum(self, plugin: Scalarization) -> None:
        w = np.array([0.2, 0.3, 0.5])
        Jn = np.array([0.9, 0.1, 0.4])
        if type(plugin).uses_epigraph:
            t = float(np.max(w * Jn))
            _, cons = plugin.formulate(list(Jn), w, t)
            assert cons and max(float(c) for c in cons) <= 1e-12
            _, cons = plugin.formulate(list(Jn), w, t - 0.01)
            assert max(float(c) for c in cons) > 0
        else:
            _, cons = plugin.formulate(list(Jn), w, None)
            assert cons == []

    def test_symbolic_weights(self, plugin: Scalarization) -> None:
        import casadi as ca

        w = ca.SX.sym("w", 3)
        J = [ca.SX.sym(f"j{i}") for i in range(3)]
        t = ca.SX.sym("t") if type(plugin).uses_epigraph else None
        obj, _cons = plugin.formulate(J, w, t)
        assert obj.shape == (1, 1)

    def test_wrong_number_of_weights(self, plugin: Scalarization) -> None:
        with pytest.raises(InputError):
            plugin.formulate([1.0, 2.0], np.array([0.5, 0.25, 0.25]), 1.0)


class SearchContract(PluginContract):
    """Every search: valid weights only, deterministic replay, its budget, one tell per ask.

    The fitness told is random (seeded) with a share of failed evaluations
    (penalty value, ``failed`` flag); a search with ``n_fit = "any"`` gets
    three labelled fitness columns.
    """

    family = "searches"
    n_obj = 3
    penalty = 1.0e3

    @staticmethod
    def _labels(plugin: Search) -> list[str]:
        return [] if type(plugin).n_fit == 1 else ["dev_a", "dev_b", "dev_c"]

    def _drive(self, plugin: Search, seed: int, max_rounds: int = 200,
               perturb_global_rng: bool = False) -> list[np.ndarray]:
        plugin.start(self.n_obj, seed, fit_labels=self._labels(plugin))
        asked: list[np.ndarray] = []
        rng = np.random.default_rng(seed)
        n_fit = 1 if type(plugin).n_fit == 1 else 3
        for k in range(max_rounds):
            if perturb_global_rng:
                np.random.seed(1000 + k)  # other code drawing from NumPy's global state
            W = plugin.ask()
            if len(W) == 0:
                return asked
            assert W.shape[1] == self.n_obj
            assert np.all(W >= 0), W
            assert np.all(W <= 1), W
            np.testing.assert_allclose(W.sum(axis=1), 1.0, atol=1e-9)
            asked.append(W)
            fit = rng.uniform(0, 1, (len(W), n_fit))
            failed = rng.uniform(0, 1, len(W)) < 0.1
            fit[failed] = self.penalty
            plugin.tell(W, fit, failed=failed)
        pytest.fail(f"search did not finish within {max_rounds} ask/tell rounds")

    def test_asks_valid_weights_and_finishes(self, plugin: Search) -> None:
        asked = self._drive(plugin, seed=0)
        assert asked, "a search asks for at least one weight vector"
        assert plugin.stop_reason_, "a finished search says why it stopped"

    def test_never_asks_off_the_simplex_over_seeds(self, plugin_cls: type[Search]) -> None:
        for seed in range(8):
            self._drive(plugin_cls(**plugin_cls.example_params()), seed=seed)

    def test_honours_its_budget(self, plugin_cls: type[Search]) -> None:
        plugin = plugin_cls(**plugin_cls.example_params())
        asked = self._drive(plugin, seed=1)
        budget = getattr(plugin, "budget_", None)
        if budget is not None:
            assert sum(len(W) for W in asked) <= budget

    def test_deterministic_given_seed(self, plugin_cls: type[Search]) -> None:
        a = self._drive(plugin_cls(**plugin_cls.example_params()), seed=3)
        b = self._drive(plugin_cls(**plugin_cls.example_params()), seed=3,
                        perturb_global_rng=True)
        assert len(a) == len(b)
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)

    def test_tell_once_per_ask(self, plugin: Search) -> None:
        plugin.start(self.n_obj, 0, fit_labels=self._labels(plugin))
        n_fit = plugin.n_fit_
        W = plugin.ask()
        with pytest.raises(RuntimeError):
            plugin.ask()
        plugin.tell(W, np.zeros((len(W), n_fit)))
        with pytest.raises(RuntimeError):
            plugin.tell(W, np.zeros((len(W), n_fit)))

    def test_nan_fitness_rejected(self, plugin: Search) -> None:
        plugin.start(self.n_obj, 0, fit_labels=self._labels(plugin))
        W = plugin.ask()
        with pytest.raises(InputError):
            plugin.tell(W, np.full((len(W), plugin.n_fit_), np.nan))


class SolverContract(PluginContract):
    family = "solvers"

    def test_declares_requirements(self, plugin_cls: type[Solver]) -> None:
        req = plugin_cls.requires
        assert isinstance(req, frozenset) and req, "a solver declares the capabilities it needs"

    def test_rejects_incompatible_model_and_bad_weights(self, plugin: Solver) -> None:
        class Bare(Model):
            capabilities = frozenset({"nothing-at-all"})

            def __init__(self) -> None:
                pass

            def _signals(self) -> dict[str, SignalInfo]:
                return {"x": SignalInfo("x", "1", ("x0",))}

        from paretogait.testing.toy import ToyDistance, ToySum

        obj = ToyDistance(anchor=[0.0])
        problem = Problem(Bare(), [obj, obj], ToySum(), Normalization.identity(2))
        with pytest.raises(InputError, match="needs a model with"):
            plugin.solve(problem, [0.5, 0.5])
        for bad in ([0.5], [0.7, 0.7], [-0.5, 1.5], [np.nan, 1.0]):
            with pytest.raises(InputError):
                plugin.solve(problem, bad)


class MetricContract(PluginContract):
    family = "metrics"

    def test_evaluate_signature(self, plugin_cls: type[Metric]) -> None:
        params = list(inspect.signature(plugin_cls._evaluate).parameters)
        assert params[:4] == ["self", "trajectory", "reference", "model"]


CONTRACTS: dict[str, type[Any]] = {
    "models": ModelContract,
    "objectives": ObjectiveContract,
    "scalarizations": ScalarizationContract,
    "solvers": SolverContract,
    "searches": SearchContract,
    "metrics": MetricContract,
}
