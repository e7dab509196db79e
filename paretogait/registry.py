"""Plugin discovery over ``importlib.metadata`` entry points.

Every family is the entry-point group ``paretogait.<family>`` (see
:data:`paretogait.interfaces.FAMILIES`).  Built-ins register through the
project's own ``pyproject.toml`` exactly as a third party would.

* Discovery is cached; :func:`refresh` forgets the cache (after installing a
  package, or in tests that add entry points).
* A plugin that fails to import, or breaks a contract, never breaks
  discovery: it is listed with its error (``paretogait plugins list`` shows
  it) and a warning is issued; asking for it by name raises its error.
* A duplicate name in a family names both distributions.
* An unknown name is answered with the available names and a close match.

Example
-------
>>> from paretogait import registry
>>> cls = registry.get("searches", "lattice")
>>> cls.plugin_name
'lattice'
"""

from __future__ import annotations

import difflib
import inspect
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import metadata
from typing import Any

from paretogait.errors import PluginError, PluginNotFoundError
from paretogait.interfaces import FAMILIES, Plugin

__all__ = ["PluginEntry", "available", "check_plugin_class", "create", "entries", "get", "refresh"]

GROUP_PREFIX = "paretogait."
_SINGULAR = {
    "models": "model",
    "objectives": "objective",
    "scalarizations": "scalarization",
    "solvers": "solver",
    "searches": "search",
    "metrics": "metric",
}


@dataclass
class PluginEntry:
    """One registered plugin: where it comes from and whether it loaded."""

    family: str
    name: str
    value: str
    distribution: str
    version: str
    cls: type[Plugin] | None = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        return self.cls is not None and self.error is None


_cache: dict[str, dict[str, PluginEntry]] = {}
#: Extra entry points (used by tests and by ``register`` for in-process plugins).
_extra: list[tuple[str, metadata.EntryPoint, str, str]] = []


def refresh() -> None:
    """Forget discovered plugins; the next look-up scans the entry points again."""
    _cache.clear()


def register(family: str, name: str, value: str, *, distribution: str = "<local>",
             version: str = "0") -> None:
    """Register an entry point in-process (``module:Class``), as if a package declared it."""
    _check_family(family)
    ep = metadata.EntryPoint(name=name, value=value, group=GROUP_PREFIX + family)
    _extra.append((family, ep, distribution, version))
    refresh()


def unregister_local() -> None:
    """Drop every in-process registration (tests)."""
    _extra.clear()
    refresh()


def _check_family(family: str) -> None:
    if family not in FAMILIES:
        raise PluginError(
            f"unknown plugin family {family!r}; families are: {', '.join(FAMILIES)}"
        )


def check_plugin_class(family: str, name: str, obj: Any) -> type[Plugin]:
    """Reject a loaded object that does not honour the family contract.

    The message names the plugin and the method at fault.
    """
    from paretogait import interfaces

    base = {
        "models": interfaces.Model,
        "objectives": interfaces.Objective,
        "scalarizations": interfaces.Scalarization,
        "solvers": interfaces.Solver,
        "searches": interfaces.Search,
        "metrics": interfaces.Metric,
    }[family]
    if not (inspect.isclass(obj) and issubclass(obj, base)):
        raise PluginError(
            f"plugin {name!r} of family {family!r} must be a subclass of "
            f"paretogait.interfaces.{base.__name__}; got {obj!r}"
        )
    method = FAMILIES[family]
    impl = getattr(obj, method, None)
    if impl is None or getattr(impl, "__isabstractmethod__", False):
        raise PluginError(
            f"plugin {name!r} ({obj.__module__}.{obj.__qualname__}) does not implement "
            f"the required method {method}()"
        )
    sig = inspect.signature(obj.__init__)
    for p in sig.parameters.values():
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            star = "*" if p.kind is p.VAR_POSITIONAL else "**"
            raise PluginError(
                f"plugin {name!r} ({obj.__module__}.{obj.__qualname__}): __init__ takes "
                f"{star}{p.name}; plugin constructors must list keyword-only settings"
            )
        if p.name != "self" and p.kind is not p.KEYWORD_ONLY:
            raise PluginError(
                f"plugin {name!r} ({obj.__module__}.{obj.__qualname__}): __init__ parameter "
                f"{p.name!r} must be keyword-only (write `def __init__(self, *, {p.name}...)`)"
            )
    return obj


def _discover(family: str) -> dict[str, PluginEntry]:
    group = GROUP_PREFIX + family
    found: list[tuple[metadata.EntryPoint, str, str]] = []
    for dist in metadata.distributions():
        dist_name = dist.metadata["Name"] or "?"
        for ep in dist.entry_points:
            if ep.group == group:
                found.append((ep, dist_name, dist.version))
    for fam, ep, dist_name, version in _extra:
        if fam == family:
            found.append((ep, dist_name, version))

    result: dict[str, PluginEntry] = {}
    seen_dist: dict[str, set[str]] = {}
    for ep, dist_name, version in found:
        if ep.name in result:
            prev = result[ep.name]
            if prev.value == ep.value and prev.distribution == dist_name:
                continue  # the same distribution seen twice on sys.path
            if dist_name in seen_dist.get(ep.name, set()):
                continue
            msg = (
                f"plugin name {ep.name!r} of family {family!r} is registered twice: by "
                f"{prev.distribution} ({prev.value}) and by {dist_name} ({ep.value})"
            )
            warnings.warn(msg, stacklevel=3)
            prev.error = msg
            prev.cls = None
            seen_dist[ep.name].add(dist_name)
            continue
        entry = PluginEntry(family, ep.name, ep.value, dist_name, version)
        seen_dist[ep.name] = {dist_name}
        try:
            obj = ep.load()
            cls = check_plugin_class(family, ep.name, obj)
            entry.cls = cls
        except Exception as exc:  # noqa: BLE001 - a broken plugin never breaks discovery
            entry.error = f"{type(exc).__name__}: {exc}"
            warnings.warn(
                f"paretogait plugin {ep.name!r} ({family}, from {dist_name}) failed to load: "
                f"{entry.error}",
                stacklevel=3,
            )
        result[ep.name] = entry
    return dict(sorted(result.items()))


def entries(family: str) -> dict[str, PluginEntry]:
    """Every registered plugin of a family (loaded or broken), by name."""
    _check_family(family)
    if family not in _cache:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            _cache[family] = _discover(family)
    return _cache[family]


def available(family: str) -> list[str]:
    """Names of the plugins of a family that load without error."""
    return [n for n, e in entries(family).items() if e.ok]


def get(family: str, name: str) -> type[Plugin]:
    """The plugin class registered under ``name``; clear errors otherwise."""
    fam_entries = entries(family)
    entry = fam_entries.get(name)
    if entry is None:
        names = available(family)
        close = difflib.get_close_matches(name, list(fam_entries), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ";"
        raise PluginNotFoundError(
            f"unknown {_SINGULAR[family]} plugin {name!r}{hint} "
            f"available: {', '.join(names) or '(none)'}"
        )
    if not entry.ok:
        raise PluginError(f"plugin {name!r} ({family}) cannot be used: {entry.error}")
    assert entry.cls is not None
    cls = entry.cls
    if cls.plugin_name != name:
        cls.plugin_name = name
    return cls


def create(family: str, name: str, params: dict[str, Any] | None = None,
           *, where: str | None = None) -> Plugin:
    """Build a plugin from its name and settings, validating the settings.

    ``where`` is the key path used in error messages (``"model"``,
    ``"objectives[2]"``).
    """
    from paretogait.config import validate_plugin_params

    try:
        cls = get(family, name)
    except PluginNotFoundError as exc:
        raise PluginNotFoundError(f"{where or family}.name: {exc}") from None
    clean = validate_plugin_params(cls, params or {}, where=where or family)
    try:
        obj = cls(**clean)
    except PluginError:
        raise
    except (TypeError, ValueError) as exc:
        raise PluginError(f"{where or family}: plugin {name!r} rejected its settings: {exc}") from None
    obj.plugin_name = name  # instance attribute: the name it was created under
    return obj


def describe(family: str) -> Iterable[PluginEntry]:
    """Entries of a family, for listings."""
    return entries(family).values()
