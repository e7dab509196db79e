"""A stick-figure animation of a stored gait, drawn from the model's own geometry.

The model's MuJoCo view (``Model.mujoco_view()``) gives the bodies and their
geoms: for every sampled instant the stored generalized coordinates ``q`` go
into ``qpos`` and ``mujoco.mj_kinematics`` places every geom; capsules are
drawn as segments, spheres (the contact spheres) as circles, in the sagittal
plane (MuJoCo x forward, z up).  Ground reaction force arrows start at the
centroid of the foot's contact spheres (projected on the ground; the centre
of pressure is not stored) with a length of 0.5 m per body weight.
Nothing about the body is written here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from paretogait.errors import InputError

__all__ = ["can_animate", "segments_at", "write_gif"]

#: Arrow length per body weight of force (m / BW).
ARROW_M_PER_BW = 0.5


def can_animate(model: Any, traj: Any) -> str:
    """``""`` when the gait can be animated, else why not (one line)."""
    if "mujoco" not in getattr(model, "capabilities", frozenset()):
        return f"model {model.plugin_name!r} has no MuJoCo view: no stick figure"
    if "q" not in traj.cycle:
        return "the evaluation stores no full-cycle coordinates q: no stick figure"
    return ""


def segments_at(model: Any, q_cycle: np.ndarray, labels: tuple[str, ...]) -> list[dict[str, Any]]:
    """Per sampled instant: capsule segments ``(k, 2, 2)``, spheres ``(m, 3)`` (x, z, r) and sides."""
    import mujoco

    view = model.mujoco_view()
    m = view.model
    d = mujoco.MjData(m)
    names = list(view.coordinate_names)
    order = [labels.index(c) for c in names]
    caps = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]
    spheres = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE]
    out = []
    nq_ours = len(view.params.coordinates)
    for k in range(q_cycle.shape[1]):
        q = np.zeros(nq_ours)
        q_sel = q_cycle[order, k]
        for c, v in zip(names, q_sel):
            q[view.params.coordinate_index(c)] = v
        d.qpos[:] = view.q_to_qpos(q)
        mujoco.mj_kinematics(m, d)
        seg = []
        for g in caps:
            c = d.geom_xpos[g]
            axis = d.geom_xmat[g].reshape(3, 3)[:, 2]
            h = m.geom_size[g][1]
            a, b = c - h * axis, c + h * axis
            seg.append([[a[0], a[2]], [b[0], b[2]]])
        sph = [[d.geom_xpos[g][0], d.geom_xpos[g][2], m.geom_size[g][0]] for g in spheres]
        side = [view.sphere_side.get(g, "") for g in spheres]
        out.append({"segments": np.array(seg), "spheres": np.array(sph), "side": side})
    return out


def write_gif(model: Any, traj: Any, path: Path, *, instants: int = 51,
              fps: int = 20, bodyweight: float | None = None) -> int:
    """Write the animation of the full cycle; returns the number of frames (= sampled instants).

    ``instants`` points are sampled evenly over 0-100 % of the stored cycle.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from PIL import Image

    why = can_animate(model, traj)
    if why:
        raise InputError(why)
    if instants < 2:
        raise InputError(f"a stick figure needs at least 2 instants; got {instants}")
    percent = np.asarray(traj.percent, dtype=float)
    grid = np.linspace(percent[0], percent[-1], instants)
    q_all = np.asarray(traj.cycle["q"], dtype=float)
    q = np.array([np.interp(grid, percent, row) for row in q_all])
    frames = segments_at(model, q, tuple(traj.labels["q"]))
    grfs: dict[str, np.ndarray] = {}
    bw = bodyweight or float(getattr(model, "weight", 0.0)) or 1.0
    for side in ("r", "l"):
        name = f"grf_{side}"
        if name in traj.cycle:
            g = np.asarray(traj.cycle[name], dtype=float)
            grfs[side] = np.array([np.interp(grid, percent, row) for row in g[:2]]) / bw
    xs = np.concatenate([f["segments"][..., 0].ravel() for f in frames])
    zs = np.concatenate([f["segments"][..., 1].ravel() for f in frames])
    xlo, xhi = float(xs.min()) - 0.3, float(xs.max()) + 0.3
    zhi = float(zs.max()) + 0.15
    colours = {"r": "#c0392b", "l": "#2c3e50", "": "#7f8c8d"}
    images = []
    fig, ax = plt.subplots(figsize=(max(4.0, 2.2 * (xhi - xlo)), 3.4), dpi=100)
    for k, f in enumerate(frames):
        ax.clear()
        ax.axhline(0.0, color="#95a5a6", lw=1)
        for s in f["segments"]:
            ax.plot(s[:, 0], s[:, 1], color="#34495e", lw=3, solid_capstyle="round")
        for (x, z, r), side in zip(f["spheres"], f["side"]):
            ax.add_patch(plt.Circle((x, z), r, color=colours.get(side, "#7f8c8d"), fill=False))
        for side, g in grfs.items():
            pts = [p for p, s in zip(f["spheres"], f["side"]) if s == side]
            if not pts or abs(g[1, k]) < 1e-3:
                continue
            x0 = float(np.mean([p[0] for p in pts]))
            ax.annotate("", xy=(x0 + ARROW_M_PER_BW * g[0, k], ARROW_M_PER_BW * g[1, k]),
                        xytext=(x0, 0.0),
                        arrowprops={"arrowstyle": "->", "color": colours[side], "lw": 1.5})
        ax.set_xlim(xlo, xhi)
        ax.set_ylim(-0.05, zhi)
        ax.set_aspect("equal")
        ax.set_xlabel("forward position [m]")
        ax.set_ylabel("height [m]")
        ax.set_title(f"{grid[k]:.0f} % of the gait cycle (GRF arrows {ARROW_M_PER_BW} m/BW)",
                     fontsize=9)
        fig.tight_layout()
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3].copy()))
    plt.close(fig)
    path = Path(path)
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps),
                   loop=0, optimize=False, disposal=2)
    return len(images)
