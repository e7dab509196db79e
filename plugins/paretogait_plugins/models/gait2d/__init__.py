"""gait2d: the planar musculoskeletal gait model of paretogait.

One parameter file (``data/models/gait2d/parameters.toml``), two views:
``Gait2D.casadi_view()`` (CasADi Functions for direct collocation) and
``Gait2D.mujoco_view()`` (generated MJCF for forward simulation).  Importing
this package is cheap: CasADi and MuJoCo load when a view is built.
"""

from __future__ import annotations

from .model import Gait2D, default_parameter_file

__all__ = ["Gait2D", "default_parameter_file"]
