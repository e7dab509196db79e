"""Plugin discovery: built-ins, unknown names, broken and duplicate plugins, contracts."""

from __future__ import annotations

import sys
import textwrap
import types
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from paretogait import registry
from paretogait.errors import ConfigError, PluginError, PluginNotFoundError
from paretogait.interfaces import FAMILIES, Model, Search


@pytest.fixture(autouse=True)
def _clean_registry() -> Iterator[None]:
    """Every test starts from a fresh scan and leaves no local registration behind."""
    saved = list(registry._extra)
    registry.refresh()
    yield
    registry._extra[:] = saved
    registry.refresh()


def _quiet_entries(family: str) -> dict[str, registry.PluginEntry]:
    """``registry.entries`` with its load warnings recorded (not shown)."""
    with warnings.catch_warnings(record=True):
        return registry.entries(family)


# ------------------------------------------------------------------ built-ins
@pytest.mark.parametrize(
    ("family", "names"),
    [
        ("searches", {"fixed", "lattice"}),
        ("scalarizations", {"chebyshev", "augmented_chebyshev", "weighted_sum"}),
        ("solvers", {"toy_analytic"}),
        ("models", {"toy_point"}),
        ("objectives", {"toy_distance"}),
        ("metrics", {"rms_sd"}),
    ],
)
def test_builtins_are_available(family: str, names: set[str]) -> None:
    with warnings.catch_warnings(record=True):
        avail = registry.available(family)
    assert names <= set(avail)
    assert avail == sorted(avail)
    for name in names:
        entry = registry.entries(family)[name]
        assert entry.ok and entry.error is None
        assert entry.distribution == "paretogait"
        assert entry.family == family


def test_get_returns_class_with_its_registered_name() -> None:
    from paretogait_plugins.searches.lattice import SimplexLattice

    cls = registry.get("searches", "lattice")
    assert cls is SimplexLattice
    assert cls.plugin_name == "lattice"


def test_builtin_classes_match_their_family() -> None:
    import paretogait.interfaces as itf

    bases = {
        "models": itf.Model, "objectives": itf.Objective, "scalarizations": itf.Scalarization,
        "solvers": itf.Solver, "searches": itf.Search, "metrics": itf.Metric,
    }
    for family in FAMILIES:
        for name, entry in _quiet_entries(family).items():
            if entry.ok:
                assert issubclass(entry.cls, bases[family]), (family, name)


# -------------------------------------------------------------- unknown names
def test_unknown_name_lists_available_and_suggests_close_match() -> None:
    with pytest.raises(PluginNotFoundError) as info:
        registry.get("searches", "latice")
    msg = str(info.value)
    assert "'latice'" in msg
    assert "did you mean 'lattice'?" in msg
    assert "fixed" in msg and "lattice" in msg
    # also a LookupError, for callers that catch that
    assert isinstance(info.value, LookupError)


def test_unknown_name_message_uses_the_singular_family_name() -> None:
    with pytest.raises(PluginNotFoundError, match=r"^unknown search plugin 'latice'"):
        registry.get("searches", "latice")
    with pytest.raises(PluginNotFoundError, match=r"^unknown scalarization plugin 'chebyshv'"):
        registry.get("scalarizations", "chebyshv")


def test_unknown_name_without_close_match_has_no_suggestion() -> None:
    with pytest.raises(PluginNotFoundError) as info:
        registry.get("solvers", "qqqqqqqq")
    msg = str(info.value)
    assert "did you mean" not in msg
    assert "toy_analytic" in msg


@pytest.mark.parametrize(
    "call",
    [
        lambda: registry.available("serches"),
        lambda: registry.entries("serches"),
        lambda: registry.get("serches", "lattice"),
        lambda: registry.create("serches", "lattice"),
        lambda: registry.register("serches", "x", "os:path"),
    ],
)
def test_unknown_family_lists_families(call: Callable[[], object]) -> None:
    with pytest.raises(PluginError) as info:
        call()
    msg = str(info.value)
    assert "unknown plugin family" in msg
    assert "'serches'" in msg
    for family in FAMILIES:
        assert family in msg


# ----------------------------------------------------- fake distributions
_GOOD_SEARCH = """
    import numpy as np
    from paretogait.interfaces import Search

    class Good(Search):
        def __init__(self, *, n: int = 1) -> None:
            self.n = n

        def _ask(self):
            return np.zeros((0, 1))
"""


@pytest.fixture
def fake_dist(tmp_path: Path) -> Iterator[Callable[..., Path]]:
    """Make installed-looking distributions (a ``.dist-info`` folder on ``sys.path``)."""
    modules: list[str] = []
    with pytest.MonkeyPatch.context() as mp:

        def make(dist: str, entry_points: dict[str, dict[str, str]],
                 modules_src: dict[str, str] | None = None, *, folder: str | None = None) -> Path:
            root = tmp_path / (folder or dist)
            info = root / f"{dist}-0.1.dist-info"
            info.mkdir(parents=True)
            (info / "METADATA").write_text(
                f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n", encoding="utf-8"
            )
            lines = []
            for group, eps in entry_points.items():
                lines.append(f"[{group}]")
                lines += [f"{name} = {value}" for name, value in eps.items()]
            (info / "entry_points.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")
            for mod, src in (modules_src or {}).items():
                (root / f"{mod}.py").write_text(textwrap.dedent(src), encoding="utf-8")
                modules.append(mod)
            mp.syspath_prepend(str(root))
            registry.refresh()
            return root

        yield make
    for mod in modules:
        sys.modules.pop(mod, None)
    registry.refresh()


def test_broken_entry_point_is_listed_with_its_error(fake_dist: Callable[..., Path]) -> None:
    fake_dist(
        "fakedist",
        {"paretogait.searches": {"broken_search": "pg_fake_broken:Thing",
                                 "good_search": "pg_fake_good:Good"}},
        {"pg_fake_broken": "raise ImportError('needs libfrobnicate')\n",
         "pg_fake_good": _GOOD_SEARCH},
    )
    with pytest.warns(UserWarning, match="broken_search.*failed to load.*libfrobnicate"):
        ents = registry.entries("searches")
    broken = ents["broken_search"]
    assert not broken.ok
    assert broken.cls is None
    assert broken.distribution == "fakedist"
    assert broken.version == "0.1"
    assert broken.value == "pg_fake_broken:Thing"
    assert "ImportError" in broken.error and "needs libfrobnicate" in broken.error
    # the others are still discovered: the good plugin of the same distribution and the built-ins
    avail = registry.available("searches")
    assert "broken_search" not in avail
    assert {"fixed", "lattice", "good_search"} <= set(avail)
    assert registry.get("searches", "good_search").__name__ == "Good"
    with pytest.raises(PluginError, match="broken_search.*needs libfrobnicate") as info:
        registry.get("searches", "broken_search")
    assert not isinstance(info.value, PluginNotFoundError)


def test_missing_module_entry_point_is_listed(fake_dist: Callable[..., Path]) -> None:
    fake_dist("fakedist", {"paretogait.solvers": {"ghost": "pg_no_such_module_xyz:Solver"}})
    ents = _quiet_entries("solvers")
    assert "ModuleNotFoundError" in ents["ghost"].error
    assert "toy_analytic" in registry.available("solvers")
    with pytest.raises(PluginError, match="pg_no_such_module_xyz"):
        registry.get("solvers", "ghost")


def test_refresh_forgets_a_removed_distribution(fake_dist: Callable[..., Path]) -> None:
    root = fake_dist("fakedist", {"paretogait.searches": {"good_search": "pg_fake_good2:Good"}},
                     {"pg_fake_good2": _GOOD_SEARCH})
    assert "good_search" in _quiet_entries("searches")
    sys.path.remove(str(root))
    # cached until refresh
    assert "good_search" in _quiet_entries("searches")
    registry.refresh()
    assert "good_search" not in _quiet_entries("searches")


def test_duplicate_name_names_both_distributions(fake_dist: Callable[..., Path]) -> None:
    fake_dist("fakedist_alpha", {"paretogait.searches": {"twin": "pg_fake_alpha:Good"}},
              {"pg_fake_alpha": _GOOD_SEARCH})
    fake_dist("fakedist_beta", {"paretogait.searches": {"twin": "pg_fake_beta:Good"}},
              {"pg_fake_beta": _GOOD_SEARCH})
    with pytest.warns(UserWarning, match="registered twice"):
        ents = registry.entries("searches")
    twin = ents["twin"]
    assert not twin.ok
    for word in ("fakedist_alpha", "fakedist_beta", "pg_fake_alpha:Good", "pg_fake_beta:Good"):
        assert word in twin.error
    assert "twin" not in registry.available("searches")
    with pytest.raises(PluginError) as info:
        registry.get("searches", "twin")
    assert "fakedist_alpha" in str(info.value) and "fakedist_beta" in str(info.value)
    # other plugins are untouched
    assert {"fixed", "lattice"} <= set(registry.available("searches"))


def test_duplicate_of_a_builtin_names_both_distributions(fake_dist: Callable[..., Path]) -> None:
    fake_dist("fakedist", {"paretogait.searches": {"lattice": "pg_fake_dup:Good"}},
              {"pg_fake_dup": _GOOD_SEARCH})
    ents = _quiet_entries("searches")
    assert "paretogait" in ents["lattice"].error and "fakedist" in ents["lattice"].error


def test_same_distribution_twice_on_path_is_not_a_duplicate(fake_dist: Callable[..., Path]) -> None:
    fake_dist("fakedist", {"paretogait.searches": {"once": "pg_fake_once:Good"}},
              {"pg_fake_once": _GOOD_SEARCH}, folder="copy1")
    fake_dist("fakedist", {"paretogait.searches": {"once": "pg_fake_once:Good"}},
              folder="copy2")
    with warnings.catch_warnings(record=True) as caught:
        ents = registry.entries("searches")
    assert ents["once"].ok, ents["once"].error
    assert not [w for w in caught if "registered twice" in str(w.message)]
    assert "once" in registry.available("searches")


# ------------------------------------------------------- in-process plugins
class KwargsSearch(Search):
    def __init__(self, **options: object) -> None:
        self.options = options

    def _ask(self) -> np.ndarray:
        return np.zeros((0, 1))


class ArgsSearch(Search):
    def __init__(self, *values: float) -> None:
        self.values = values

    def _ask(self) -> np.ndarray:
        return np.zeros((0, 1))


class PositionalOnlySearch(Search):
    def __init__(self, step: int = 1, /) -> None:
        self.step = step

    def _ask(self) -> np.ndarray:
        return np.zeros((0, 1))


class NoAskSearch(Search):
    def __init__(self, *, n: int = 1) -> None:
        self.n = n


class NotAPlugin:
    def __init__(self, *, n: int = 1) -> None:
        self.n = n

    def _ask(self) -> np.ndarray:
        return np.zeros((0, 1))


class AModel(Model):
    def __init__(self) -> None:
        pass

    def _signals(self) -> dict:
        return {}


class LocalSearch(Search):
    """A valid in-process search with typed settings."""

    def __init__(self, *, count: int = 2, scale: float = 1.0, label: str = "x",
                 flags: list[int] | None = None) -> None:
        if count < 0:
            raise ValueError(f"The 'count' parameter of local_search must be >= 0; got {count}")
        self.count = count
        self.scale = scale
        self.label = label
        self.flags = flags

    def _ask(self) -> np.ndarray:
        return np.zeros((0, 1))


def not_a_class() -> None:
    pass


@pytest.fixture
def local_module(monkeypatch: pytest.MonkeyPatch) -> str:
    """A module named in entry-point values (``pg_regtest_local:KwargsSearch``...)."""
    mod = types.ModuleType("pg_regtest_local")
    for obj in (KwargsSearch, ArgsSearch, PositionalOnlySearch, NoAskSearch, NotAPlugin,
                AModel, LocalSearch, not_a_class):
        setattr(mod, obj.__name__, obj)
    monkeypatch.setitem(sys.modules, "pg_regtest_local", mod)
    return "pg_regtest_local"


def test_register_and_unregister_local(local_module: str) -> None:
    registry.register("searches", "local_search", f"{local_module}:LocalSearch",
                      distribution="mydist", version="2.0")
    entry = _quiet_entries("searches")["local_search"]
    assert entry.ok
    assert (entry.distribution, entry.version) == ("mydist", "2.0")
    assert registry.get("searches", "local_search") is LocalSearch
    assert "local_search" in registry.available("searches")
    # registered in its family only
    assert "local_search" not in _quiet_entries("solvers")
    registry.unregister_local()
    assert "local_search" not in _quiet_entries("searches")
    assert {"fixed", "lattice"} <= set(registry.available("searches"))
    with pytest.raises(PluginNotFoundError):
        registry.get("searches", "local_search")


@pytest.mark.parametrize(
    ("cls_name", "fragments"),
    [
        ("KwargsSearch", ["'bad'", "**options", "keyword-only"]),
        ("ArgsSearch", ["'bad'", "*values"]),
        ("PositionalOnlySearch", ["'bad'", "'step'", "must be keyword-only"]),
        ("NoAskSearch", ["'bad'", "NoAskSearch", "_ask()"]),
        ("NotAPlugin", ["'bad'", "subclass of paretogait.interfaces.Search"]),
        ("AModel", ["'bad'", "subclass of paretogait.interfaces.Search"]),
        ("not_a_class", ["'bad'", "subclass of paretogait.interfaces.Search"]),
    ],
)
def test_contract_violation_is_rejected_at_load(local_module: str, cls_name: str,
                                                fragments: list[str]) -> None:
    registry.register("searches", "bad", f"{local_module}:{cls_name}")
    with pytest.warns(UserWarning, match="'bad'.*failed to load"):
        entry = registry.entries("searches")["bad"]
    assert not entry.ok and entry.cls is None
    assert "PluginError" in entry.error
    for frag in fragments:
        assert frag in entry.error, (frag, entry.error)
    with pytest.raises(PluginError) as info:
        registry.get("searches", "bad")
    for frag in fragments:
        assert frag in str(info.value)
    # discovery of the others is unaffected
    assert {"fixed", "lattice"} <= set(registry.available("searches"))


def test_kwargs_star_is_reported_as_double_star(local_module: str) -> None:
    registry.register("searches", "bad", f"{local_module}:KwargsSearch")
    registry.register("searches", "bad2", f"{local_module}:ArgsSearch")
    ents = _quiet_entries("searches")
    assert "takes **options" in ents["bad"].error
    assert "takes *values" in ents["bad2"].error


def test_check_plugin_class_accepts_a_valid_class() -> None:
    assert registry.check_plugin_class("searches", "ok", LocalSearch) is LocalSearch
    assert registry.check_plugin_class("models", "m", AModel) is AModel
    with pytest.raises(PluginError, match="_signals"):
        registry.check_plugin_class("models", "m", type("Half", (Model,), {}))


# ------------------------------------------------------------------- create
def test_create_sets_instance_plugin_name_and_settings(local_module: str) -> None:
    registry.register("searches", "local_search", f"{local_module}:LocalSearch")
    obj = registry.create("searches", "local_search", {"count": 5, "label": "y"}, where="search")
    assert isinstance(obj, LocalSearch)
    assert obj.plugin_name == "local_search"
    assert "plugin_name" in vars(obj)
    assert (obj.count, obj.scale, obj.label, obj.flags) == (5, 1.0, "y", None)
    # an int for a float setting is accepted and stored as a float
    obj = registry.create("searches", "local_search", {"scale": 2})
    assert obj.scale == 2.0 and isinstance(obj.scale, float)


def test_create_builtin() -> None:
    obj = registry.create("searches", "lattice", {"divisions": 3}, where="search")
    assert obj.plugin_name == "lattice"
    assert obj.get_params() == {"divisions": 3, "batch_size": 0}
    assert registry.create("searches", "lattice").divisions == 4  # default


def test_create_unknown_setting_names_key_path_and_allowed() -> None:
    with pytest.raises(ConfigError) as info:
        registry.create("searches", "lattice", {"divisons": 3}, where="search")
    msg = str(info.value)
    assert msg.startswith("search.divisons:")
    assert "unknown setting" in msg and "'lattice'" in msg
    assert "allowed: divisions, batch_size" in msg


def test_create_key_path_defaults_to_family() -> None:
    with pytest.raises(ConfigError, match=r"^searches\.divisons:"):
        registry.create("searches", "lattice", {"divisons": 3})


@pytest.mark.parametrize("value", ["4", 4.0, True, [4]])
def test_create_wrong_type_is_config_error(value: object) -> None:
    with pytest.raises(ConfigError) as info:
        registry.create("searches", "lattice", {"divisions": value}, where="search")
    msg = str(info.value)
    assert msg.startswith("search.divisions:")
    assert "integer" in msg
    assert repr(value) in msg


def test_create_nested_wrong_type_names_the_setting(local_module: str) -> None:
    registry.register("searches", "local_search", f"{local_module}:LocalSearch")
    with pytest.raises(ConfigError, match=r"^search\.flags\[1\]: .*integer"):
        registry.create("searches", "local_search", {"flags": [1, "two"]}, where="search")


def test_create_missing_required_setting() -> None:
    with pytest.raises(ConfigError, match=r"^search\.weights: required setting of plugin 'fixed'"):
        registry.create("searches", "fixed", {}, where="search")


def test_create_constructor_rejection_is_plugin_error(local_module: str) -> None:
    registry.register("searches", "local_search", f"{local_module}:LocalSearch")
    with pytest.raises(PluginError,
                       match=r"^search: plugin 'local_search' rejected its settings: .*count"):
        registry.create("searches", "local_search", {"count": -1}, where="search")


@pytest.mark.parametrize(("family", "name", "params", "message"), [
    ("searches", "lattice", {"divisions": 0}, "search.divisions: must be >= 1; got 0"),
    ("searches", "lattice", {"divisions": 201},
     "search.divisions: must be <= 200 (the limit); got 201"),
    ("searches", "lattice", {"batch_size": -1}, "search.batch_size: must be >= 0; got -1"),
    ("searches", "fixed", {"weights": []}, "search.weights: must have at least 1 entries"),
    ("scalarizations", "augmented_chebyshev", {"rho": -0.5}, "search.rho: must be >= 0"),
    ("scalarizations", "augmented_chebyshev", {"rho": float("nan")},
     "search.rho: must be a finite number (not NaN or inf); got nan"),
    ("objectives", "soft_max_activation", {"exponent": 0.0}, "search.exponent: must be > 0"),
    ("objectives", "metabolic_rate", {"exponent": float("inf")}, "search.exponent: must be a finite"),
    ("objectives", "cost_of_transport", {"body_mass": -3.0}, "search.body_mass: must be > 0"),
    ("metrics", "rms_sd", {"quantities": []}, "search.quantities: must have at least 1 entries"),
    ("metrics", "rms_sd", {"quantities": ["a", "a"]}, "search.quantities: lists a name twice"),
    ("models", "toy_point", {"dim": 0}, "search.dim: must be >= 1; got 0"),
    ("models", "toy_point", {"dim": 10**12}, "search.dim: must be <= 1000 (the limit)"),
    ("solvers", "toy_analytic", {"delay": -1.0}, "search.delay: must be >= 0"),
    ("solvers", "toy_analytic", {"tol": 0.0}, "search.tol: must be > 0"),
])
def test_constraints_declared_in_the_signature(family: str, name: str, params: dict,
                                               message: str) -> None:
    """Constraints written once as ``Annotated[..., Field(...)]`` are checked by create()."""
    with pytest.raises(ConfigError) as info:
        registry.create(family, name, params, where="search")
    assert str(info.value).startswith(message)


def test_misspelt_setting_is_named_before_the_missing_one() -> None:
    with pytest.raises(ConfigError) as info:
        registry.create("metrics", "rms_sd", {"quantites": ["knee_angle"]}, where="m")
    msg = str(info.value)
    assert msg.startswith("m.quantites: unknown setting of plugin 'rms_sd' "
                          "(did you mean 'quantities'?); allowed: quantities")


def test_create_reports_every_error_count(local_module: str) -> None:
    registry.register("searches", "local_search", f"{local_module}:LocalSearch")
    with pytest.raises(ConfigError, match=r"\(and 1 more error\(s\)\)"):
        registry.create("searches", "local_search", {"count": "a", "scale": "b"}, where="s")


def test_create_unknown_plugin_is_not_found() -> None:
    with pytest.raises(PluginNotFoundError, match="did you mean 'lattice'"):
        registry.create("searches", "latice", {"divisions": 3})
