"""Forward-simulation lower level (issue 5): seed 001's reflex FSM controller on gait2d's MuJoCo view.

* :mod:`.parameters`: the named, bounded design vector (:class:`DesignSpace`).
* :mod:`.controller`: :class:`ReflexController` (per-limb FSM, Table 1 laws, neural delays).
* :mod:`.simulate`: :func:`simulate` (MuJoCo forward simulation with fall / numerical checks).
* :mod:`.kernel`: the compiled (Numba) simulation loop; :mod:`.design`: controller + initial state;
  :mod:`.fitness`: the CMA-ES fitness; :mod:`.optimize`: CMA-ES; :mod:`.record`: the study record.
* :mod:`.solver`: :class:`ReflexSolver`, the ``reflex`` solver plugin.
"""

from .controller import ReflexController
from .parameters import DesignSpace, ParameterBoundsError, ParameterSpec, UncoveredMuscleError
from .simulate import SimulationResult, default_initial_state, simulate
from .solver import ReflexSolver, load_design, save_design

__all__ = [
    "DesignSpace",
    "ParameterBoundsError",
    "ParameterSpec",
    "ReflexController",
    "ReflexSolver",
    "SimulationResult",
    "UncoveredMuscleError",
    "default_initial_state",
    "load_design",
    "save_design",
    "simulate",
]
