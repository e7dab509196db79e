"""The report's matplotlib figures (each function returns a ``Figure``; nothing is shown)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "ANGLES",
    "EMG_MAP",
    "FORCES",
    "MOMENTS",
    "activation_figure",
    "cma_figure",
    "compare_figure",
    "convergence_figure",
    "curve_figure",
    "fsm_figure",
    "scatter_matrix",
]

#: Figure groups by reference quantity (those a model maps and a study stores are drawn).
ANGLES = ("pelvis_tilt", "lumbar_extension", "hip_flexion", "knee_angle", "ankle_angle")
FORCES = ("grf_vertical", "grf_ap")
MOMENTS = ("hip_moment", "knee_moment", "ankle_moment")

#: Model muscle (right leg, without the ``_r``) -> EMG channel of the reference data
#: (Falisse et al. 2019 have 14 channels).  Muscles without a matching channel
#: (biceps femoris short head, gluteus maximus, iliopsoas) are drawn without EMG.
EMG_MAP = {
    "hamstrings": "emg_hamstrings_medialis",
    "rectus_femoris": "emg_rectus_femoris",
    "vasti": "emg_vastus_lateralis",
    "gastrocnemius": "emg_gastrocnemius_medialis",
    "soleus": "emg_soleus",
    "tibialis_anterior": "emg_tibialis_anterior",
}

_TITLES = {
    "pelvis_tilt": "pelvis tilt", "lumbar_extension": "lumbar extension",
    "hip_flexion": "hip flexion", "knee_angle": "knee angle (extension +)",
    "ankle_angle": "ankle angle (dorsiflexion +)", "grf_vertical": "vertical GRF",
    "grf_ap": "fore-aft GRF (forward +)", "hip_moment": "hip moment (flexion +)",
    "knee_moment": "knee moment (extension +)", "ankle_moment": "ankle moment (dorsiflexion +)",
}

_PRED = "#c0392b"
_BAND = "#7f8c8d"


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _grid(n: int) -> tuple[int, int]:
    cols = min(n, 3)
    return (n + cols - 1) // cols, cols


def curve_figure(curves: dict[str, Any], names: Sequence[str], title: str,
                 *, label: str = "predicted") -> Any:
    """One panel per quantity: the reference mean +-1 SD band under the predicted curve."""
    plt = _plt()
    names = [q for q in names if q in curves]
    rows, cols = _grid(len(names))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    for ax, q in zip(axes.ravel(), names):
        c = curves[q]
        if c.mean is not None:
            if c.sd is not None:
                ax.fill_between(c.percent, c.mean - c.sd, c.mean + c.sd, color=_BAND, alpha=0.3,
                                lw=0, label="experiment mean \u00b11 SD", zorder=1)
            ax.plot(c.percent, c.mean, color=_BAND, lw=1.2, ls="--", zorder=2,
                    label="experiment mean" if c.sd is None else None)
        ax.plot(c.percent, c.predicted, color=_PRED, lw=2.0, label=label, zorder=3)
        ax.set_title(_TITLES.get(q, q), fontsize=10)
        ax.set_xlabel("gait cycle [%]")
        ax.set_ylabel(f"{q} [{c.unit}]")
        ax.set_xlim(0, 100)
        ax.grid(alpha=0.3)
    if names:
        axes.ravel()[0].legend(fontsize=8, loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def activation_figure(percent: np.ndarray, activations: dict[str, np.ndarray],
                      emg: dict[str, tuple[str, np.ndarray]]) -> Any:
    """Right-leg activations; EMG envelopes (scaled to the activation's peak) where mapped."""
    plt = _plt()
    names = list(activations)
    rows, cols = _grid(len(names))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows), squeeze=False)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    for ax, m in zip(axes.ravel(), names):
        a = activations[m]
        if m in emg:
            channel, env = emg[m]
            peak = float(np.nanmax(env)) if np.isfinite(env).any() else 0.0
            scaled = env * (float(np.max(a)) / peak) if peak > 0 else env
            ax.fill_between(percent, 0, scaled, color=_BAND, alpha=0.35, lw=0,
                            label=f"{channel} (scaled to peak)")
        ax.plot(percent, a, color=_PRED, lw=2.0, label="activation")
        ax.set_title(m, fontsize=10)
        ax.set_xlabel("gait cycle [%]")
        ax.set_ylabel("activation [-]")
        ax.set_xlim(0, 100)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle("muscle activations (right leg) against EMG envelopes")
    fig.tight_layout()
    return fig


def scatter_matrix(values: np.ndarray, names: Sequence[str], front: np.ndarray,
                   title: str, *, unit: str = "-") -> Any:
    """Pairwise scatter of ``values`` (rows = evaluations); ``front`` (bool) highlighted."""
    plt = _plt()
    k = len(names)
    fig, axes = plt.subplots(k, k, figsize=(2.4 * k + 1, 2.4 * k + 0.5), squeeze=False)
    for i in range(k):
        for j in range(k):
            ax = axes[i, j]
            if i == j:
                finite = values[:, i][np.isfinite(values[:, i])]
                ax.hist(finite, bins=min(20, max(finite.size, 1)), color=_BAND)
            else:
                ax.scatter(values[~front, j], values[~front, i], s=10, color=_BAND,
                           label="dominated")
                ax.scatter(values[front, j], values[front, i], s=18, color=_PRED,
                           label="non-dominated")
            if i == k - 1:
                ax.set_xlabel(f"{names[j]} [{unit}]", fontsize=8)
            if j == 0:
                ax.set_ylabel(f"{names[i]} [{unit}]" if i else "count [-]", fontsize=8)
            ax.tick_params(labelsize=7)
    if k > 1:
        axes[min(1, k - 1), 0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def convergence_figure(order: np.ndarray, deviation: np.ndarray, weights: np.ndarray,
                       names: Sequence[str]) -> Any:
    """Deviation per evaluation (in stored order), the best so far, and the weights over the run."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax1.plot(order, deviation, "o", ms=3, color=_BAND, label="deviation")
    best = np.fmin.accumulate(np.where(np.isfinite(deviation), deviation, np.inf))
    best = np.where(np.isfinite(best), best, np.nan)
    ax1.plot(order, best, color=_PRED, lw=2, label="best so far")
    ax1.set_ylabel("deviation [-]")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=8)
    for j, name in enumerate(names):
        ax2.plot(order, weights[:, j], lw=1.2, label=name)
    ax2.set_xlabel("evaluation (stored order) [-]")
    ax2.set_ylabel("weight [-]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=7, ncol=2)
    fig.suptitle("upper-level convergence")
    fig.tight_layout()
    return fig


def fsm_figure(time: np.ndarray, states: dict[str, np.ndarray],
               state_names: Sequence[str]) -> Any:
    """The reflex controller's state per limb over time."""
    plt = _plt()
    fig, axes = plt.subplots(len(states), 1, figsize=(9, 1.6 * len(states) + 0.6),
                             sharex=True, squeeze=False)
    for ax, (limb, s) in zip(axes[:, 0], states.items()):
        ax.step(time, s, where="post", color=_PRED, lw=1.2)
        ax.set_yticks(range(len(state_names)))
        ax.set_yticklabels(state_names, fontsize=7)
        ax.set_ylabel(f"{limb} [state]", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle("reflex controller state machine")
    fig.tight_layout()
    return fig


def cma_figure(generation: np.ndarray, series: dict[str, np.ndarray]) -> Any:
    """CMA-ES fitness per generation."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for name, y in series.items():
        ax.plot(generation, y, lw=1.5, label=name)
    ax.set_xlabel("CMA-ES generation [-]")
    ax.set_ylabel("fitness [-]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle("CMA-ES fitness per generation")
    fig.tight_layout()
    return fig


def compare_figure(runs: Sequence[tuple[str, dict[str, Any]]], names: Sequence[str],
                   title: str) -> Any:
    """Several studies' best predictions on one set of axes per quantity, over the reference band."""
    plt = _plt()
    names = [q for q in names if any(q in c for _, c in runs)]
    rows, cols = _grid(len(names))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, q in zip(axes.ravel(), names):
        band_done = False
        for k, (label, curves) in enumerate(runs):
            c = curves.get(q)
            if c is None:
                continue
            if c.mean is not None and c.sd is not None and not band_done:
                ax.fill_between(c.percent, c.mean - c.sd, c.mean + c.sd, color=_BAND, alpha=0.3,
                                lw=0, label="experiment mean \u00b11 SD", zorder=1)
                band_done = True
            ax.plot(c.percent, c.predicted, lw=1.8, color=colours[k % len(colours)],
                    label=label, zorder=3)
            unit = c.unit
        ax.set_title(_TITLES.get(q, q), fontsize=10)
        ax.set_xlabel("gait cycle [%]")
        ax.set_ylabel(f"{q} [{unit}]")
        ax.set_xlim(0, 100)
        ax.grid(alpha=0.3)
    if names:
        axes.ravel()[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
