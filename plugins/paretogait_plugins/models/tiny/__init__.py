"""tiny: the smallest gait model of paretogait (planar biped without arms), the contract's second model."""

from __future__ import annotations

from .model import Tiny, default_parameter_file

__all__ = ["Tiny", "default_parameter_file"]
