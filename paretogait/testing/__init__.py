"""Test helpers shipped with paretogait: an analytic toy lower level and the
conformance suites that every registered plugin of a family runs (also usable
by third-party plugin packages in their own test suites)."""

from paretogait.testing.data import shared_data_or_skip
from paretogait.testing.toy import (
    ToyAnalyticSolver,
    ToyDistance,
    ToyPointModel,
    ToySum,
    chebyshev_two_anchor,
    twin_point,
    twin_reference,
)

__all__ = [
    "ToyAnalyticSolver",
    "ToyDistance",
    "ToyPointModel",
    "ToySum",
    "chebyshev_two_anchor",
    "shared_data_or_skip",
    "twin_point",
    "twin_reference",
]
