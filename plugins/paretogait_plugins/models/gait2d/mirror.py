"""Left/right mirror map of gait2d's states, controls and signals.

In the sagittal plane mirroring swaps the right and left channels and keeps
every sign (there is no lateral coordinate): ``mirror(x)[i] = sign[i] *
x[perm[i]]`` with ``perm`` swapping ``*_r`` and ``*_l`` and ``sign`` all +1.
The signs are kept explicit so that a 3D model can reuse the interface.

For a symmetric half gait cycle of duration T at speed v (Falisse et al.
2019; Moco example2DWalking):

    q(T)    = mirror.q(q(0)) + [v T, 0, ..., 0]   (pelvis_tx advances)
    qdot(T) = mirror.q(qdot(0))
    a(T)    = mirror.muscles(a(0)),   a_torque(T) = mirror.torque_actuators(a_torque(0))
    s(T)    = mirror.apply("s", s(0))   (compliant tendons: the tendon forces, like the muscles)

and a full cycle is the half cycle followed by its mirror.  ``apply`` and
``matrix`` work on any named signal (``q``, ``qdot``, ``qddot``, ``tau``...,
``a``, ``e``, ``F_muscle``, ``edot``..., ``a_torque``, ``e_torque``); the
matrix form ``P @ x`` also works on CasADi expressions.  ``grf_r`` and
``grf_l`` swap names rather than channels (see :meth:`swap_name`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["Mirror", "mirror_permutation"]


def _swap(label: str) -> str:
    if label.endswith("_r"):
        return label[:-2] + "_l"
    if label.endswith("_l"):
        return label[:-2] + "_r"
    return label


def mirror_permutation(labels: Sequence[str]) -> np.ndarray:
    """Index permutation that swaps ``*_r`` and ``*_l`` labels (others stay)."""
    labels = list(labels)
    try:
        return np.array([labels.index(_swap(lab)) for lab in labels], dtype=int)
    except ValueError as exc:
        raise ValueError(f"labels are not left/right symmetric: {exc}") from None


@dataclass(frozen=True)
class Mirror:
    """Signed permutations for coordinates, muscles and torque actuators."""

    coordinate_names: tuple[str, ...]
    muscle_names: tuple[str, ...]
    torque_actuator_names: tuple[str, ...]
    #: the extra muscle states (``s``, ``sdot``; compliant tendons: one per muscle), none by default
    muscle_state_names: tuple[str, ...] = ()

    @property
    def q_perm(self) -> np.ndarray:
        return mirror_permutation(self.coordinate_names)

    @property
    def q_sign(self) -> np.ndarray:
        return np.ones(len(self.coordinate_names))

    @property
    def muscle_perm(self) -> np.ndarray:
        return mirror_permutation(self.muscle_names)

    @property
    def muscle_sign(self) -> np.ndarray:
        return np.ones(len(self.muscle_names))

    @property
    def actuator_perm(self) -> np.ndarray:
        return mirror_permutation(self.torque_actuator_names)

    @property
    def actuator_sign(self) -> np.ndarray:
        return np.ones(len(self.torque_actuator_names))

    # ------------------------------------------------------------ generic
    _Q_SIGNALS = ("q", "qdot", "qddot", "tau", "tau_passive", "tau_muscle", "tau_actuator")
    _M_SIGNALS = ("a", "e", "adot", "F_muscle", "edot", "lMtilde", "vM", "vMtilde")
    _A_SIGNALS = ("a_torque", "e_torque")
    _S_SIGNALS = ("s", "sdot")

    @property
    def state_perm(self) -> np.ndarray:
        return mirror_permutation(self.muscle_state_names)

    def perm_sign(self, signal: str) -> tuple[np.ndarray, np.ndarray]:
        if signal in self._Q_SIGNALS:
            return self.q_perm, self.q_sign
        if signal in self._M_SIGNALS:
            return self.muscle_perm, self.muscle_sign
        if signal in self._A_SIGNALS:
            return self.actuator_perm, self.actuator_sign
        if signal in self._S_SIGNALS:
            return self.state_perm, np.ones(len(self.muscle_state_names))
        raise KeyError(f"no channel mirror for signal {signal!r}")

    def matrix(self, signal: str) -> np.ndarray:
        """Signed permutation matrix ``P`` with ``mirror(x) = P @ x``."""
        perm, sign = self.perm_sign(signal)
        P = np.zeros((perm.size, perm.size))
        P[np.arange(perm.size), perm] = sign
        return P

    def apply(self, signal: str, x: Any) -> Any:
        """Mirror ``x`` (channels along axis 0: NumPy arrays or CasADi column/matrix)."""
        if isinstance(x, np.ndarray) or np.isscalar(x) or isinstance(x, (list, tuple)):
            perm, sign = self.perm_sign(signal)
            arr = np.asarray(x, dtype=float)
            return (sign.reshape((-1,) + (1,) * (arr.ndim - 1))) * arr[perm]
        import casadi as ca

        return ca.mtimes(ca.DM(self.matrix(signal)), x)

    @staticmethod
    def swap_name(signal: str) -> str:
        """``grf_r`` <-> ``grf_l`` (and any ``*_r``/``*_l`` signal name)."""
        return _swap(signal)

    # ------------------------------------------------------------ shortcuts
    def q(self, x: Any) -> Any:
        return self.apply("q", x)

    def muscles(self, x: Any) -> Any:
        return self.apply("a", x)

    def torque_actuators(self, x: Any) -> Any:
        return self.apply("a_torque", x)

    def mirror_state(self, q: Any, qdot: Any, a: Any, a_torque: Any) -> tuple[Any, Any, Any, Any]:
        """Mirror a state ``(q, qdot, a, a_torque)``."""
        return self.q(q), self.q(qdot), self.muscles(a), self.torque_actuators(a_torque)

    def mirror_controls(self, qddot: Any, e: Any, e_torque: Any) -> tuple[Any, Any, Any]:
        """Mirror the controls of the implicit formulation ``(qddot, e, e_torque)``."""
        return self.q(qddot), self.muscles(e), self.torque_actuators(e_torque)
