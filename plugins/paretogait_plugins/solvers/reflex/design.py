"""The full design vector of a forward-simulation prediction: controller parameters + initial state.

Seed 001 optimised 85 controller parameters and 33 initial conditions
together.  Here the controller's :class:`~.parameters.DesignSpace` (61
parameters for gait2d) is followed by 14 initial-state parameters, offsets
from :func:`~.simulate.default_initial_state`'s mid-stride posture (right leg
forward), over the model's layout (:func:`tracked_coordinates`):

* ``init.<coordinate>`` for the base orientation, the unsided joints
  (lumbar) and the hip, knee and ankle angles of both sides: angle offsets
  (rad), clipped to the joint ranges;
* ``init.speed_factor``: forward base velocity = target speed x (1 + this);
* ``init.pelvis_vy`` (m/s, the base's vertical velocity; the name is kept
  for the stored designs) and ``init.<hip/knee coordinate>_vel`` (rad/s):
  initial velocities.

The base height is not a parameter: it is set so that the lowest contact
point starts 2 mm above the ground.  The optimiser works on ``z`` in
``[0, 1]^n`` (``x = lower + z (upper - lower)``), which gives CMA-ES one
scale for every parameter.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .controller import ReflexController
from .parameters import DesignSpace, ParameterBoundsError, ParameterSpec
from .simulate import default_initial_state, place_on_ground

__all__ = ["ReflexDesign", "initial_specs", "tracked_coordinates"]


def tracked_coordinates(layout: Any) -> tuple[str, ...]:
    """Base orientation, unsided joints, then hip, knee, ankle of each side (the angles a gait
    controller and its reference compare); for gait2d pelvis_tilt, lumbar_extension, hip/knee/ankle r, l."""
    per_side = [s.coordinates[r] for s in layout.sides for r in ("hip", "knee", "ankle")]
    return (layout.base.orientation, *layout.joints.values(), *per_side)


def _velocity_coordinates(layout: Any) -> tuple[str, ...]:
    return tuple(s.coordinates[r] for s in layout.sides for r in ("hip", "knee"))


def initial_specs(layout: Any) -> list[ParameterSpec]:
    """The initial-state parameters of a layout (see the module docstring)."""
    return (
        [ParameterSpec(f"init.{c}", -0.4, 0.4, 0.0, f"initial {c} offset from the mid-stride posture (rad)")
         for c in tracked_coordinates(layout)]
        + [
            ParameterSpec("init.speed_factor", -0.5, 0.5, 0.0, "initial forward speed = target x (1 + this)"),
            ParameterSpec("init.pelvis_vy", -0.5, 0.5, 0.0, "initial vertical velocity of the floating base (m/s)"),
        ]
        + [ParameterSpec(f"init.{c}_vel", -6.0, 6.0, 0.0, f"initial {c} velocity (rad/s)")
           for c in _velocity_coordinates(layout)]
    )


class ReflexDesign:
    """Controller design space + initial-state offsets for one model."""

    def __init__(self, model: Any, *, timestep: float, controller_options: Mapping[str, Any] | None = None) -> None:
        self.model = model
        self.timestep = float(timestep)
        self.controller_options = dict(controller_options or {})
        self.controller = ReflexController.for_model(model, timestep=self.timestep, **self.controller_options)
        self.n_controller = len(self.controller.space)
        lay = model.layout()
        self.space = DesignSpace(list(self.controller.space.specs) + initial_specs(lay))
        self._layout = lay
        self._coords = lay.coordinate_names
        self._ranges = {c.name: (c.lower, c.upper) for c in lay.coordinates}
        self._angles = tracked_coordinates(lay)
        self._vels = _velocity_coordinates(lay)

    # ------------------------------------------------------------ vectors
    @property
    def names(self) -> list[str]:
        return self.space.names

    def __len__(self) -> int:
        return len(self.space)

    def to_x(self, z: np.ndarray) -> np.ndarray:
        lo, hi = self.space.lower, self.space.upper
        return lo + np.clip(np.asarray(z, dtype=float), 0.0, 1.0) * (hi - lo)

    def to_z(self, x: np.ndarray) -> np.ndarray:
        lo, hi = self.space.lower, self.space.upper
        return (self.space.check(x) - lo) / (hi - lo)

    def vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Defaults overridden by ``values``; unknown names raise :class:`ParameterBoundsError`."""
        unknown = sorted(set(values or {}) - set(self.names))
        if unknown:
            raise ParameterBoundsError(f"unknown reflex design parameter(s) {unknown}")
        return self.space.check(self.space.vector(values))

    def for_speed(self, x: np.ndarray, from_speed: float, to_speed: float) -> np.ndarray:
        """``x`` made for target ``from_speed``, with the same initial forward velocity at ``to_speed``.

        The initial velocity is ``target x (1 + init.speed_factor)``: a design
        reused at another target speed (a stage of a speed curriculum, a study
        starting from a stored design) keeps its start when the factor is
        rescaled (clipped to its bounds).
        """
        x = np.array(x, dtype=float)
        if from_speed > 0 and to_speed > 0 and abs(from_speed - to_speed) > 1e-12:
            i = self.space.index["init.speed_factor"]
            f = from_speed * (1.0 + x[i]) / to_speed - 1.0
            x[i] = min(max(f, self.space.lower[i]), self.space.upper[i])
        return x

    def controller_params(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, dtype=float)[: self.n_controller]

    # ------------------------------------------------------------ initial state
    def initial_state(self, x: np.ndarray, speed: float, base: Mapping[str, Any] | None = None) -> dict[str, np.ndarray]:
        """The initial state ``{"q", "qdot", "a", "a_torque"}`` encoded in ``x``.

        ``base``: ``{"q", "qdot", "a"}`` (model order) to offset instead of the
        default mid-stride posture (a gait reference's heel-strike state,
        :mod:`.reference`): the angle offsets are added to its angles, the
        velocity parameters to its velocities, and its activations are the
        initial ones; the forward velocity is ``speed x (1 + init.speed_factor)``
        either way.
        """
        x = np.asarray(x, dtype=float)
        g = self.space.index
        if base is None:
            st = default_initial_state(self.model, speed=speed)
        else:  # the default posture (and its kinematics evaluation) is not needed
            st = {"q": np.asarray(base["q"], dtype=float), "qdot": np.asarray(base["qdot"], dtype=float),
                  "a": np.asarray(base["a"], dtype=float),
                  "a_torque": np.zeros(self._layout.na)}
        q, qd = st["q"].copy(), st["qdot"].copy()
        c = self._coords
        base = self._layout.base
        for name in self._angles:
            i = c.index(name)
            v = q[i] + x[g[f"init.{name}"]]
            if name in self._ranges:
                lo, hi = self._ranges[name]
                v = min(max(v, lo), hi)
            q[i] = v
        qd[c.index(base.forward)] = speed * (1.0 + x[g["init.speed_factor"]])
        qd[c.index(base.vertical)] += x[g["init.pelvis_vy"]]
        for name in self._vels:
            qd[c.index(name)] += x[g[f"init.{name}_vel"]]
        place_on_ground(self.model, q)
        return {"q": q, "qdot": qd, "a": st["a"], "a_torque": st["a_torque"]}
