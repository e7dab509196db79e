"""Every registered plugin of every family passes its family's conformance suite."""

from __future__ import annotations

import pytest

from paretogait import registry
from paretogait.testing import conformance as c


def _params(family: str) -> list[str]:
    return list(registry.entries(family))


def _load(family: str, name: str) -> type:
    entry = registry.entries(family)[name]
    assert entry.ok, f"built-in or installed plugin {name!r} failed to load: {entry.error}"
    return registry.get(family, name)


def _suite(family: str, base: type) -> type:
    class Suite(base):  # type: ignore[misc, valid-type]
        @pytest.fixture(params=_params(family))
        def plugin_cls(self, request: pytest.FixtureRequest) -> type:
            return _load(family, request.param)

    Suite.__name__ = f"Test{base.__name__}"
    return Suite


TestModels = _suite("models", c.ModelContract)
TestObjectives = _suite("objectives", c.ObjectiveContract)
TestScalarizations = _suite("scalarizations", c.ScalarizationContract)
TestSolvers = _suite("solvers", c.SolverContract)
TestSearches = _suite("searches", c.SearchContract)
TestMetrics = _suite("metrics", c.MetricContract)


def test_every_family_has_builtins() -> None:
    for family in c.CONTRACTS:
        assert registry.available(family), f"no plugin of family {family!r} loads"
