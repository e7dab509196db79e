"""OpenSim export of a stored evaluation: motion and ground reaction forces as ``.mot`` files.

``<name>_motion.mot``: the full gait cycle (0-100 %, from right heel strike)
of every generalized coordinate under the model's own coordinate names
(gait2d uses OpenSim's: ``pelvis_tilt``, ``pelvis_tx``, ``hip_flexion_r``,
``knee_angle_r``...), rotations in degrees (``inDegrees=yes``), translations
in m, on a time grid ``percent / 100 * stride time``.

``<name>_grf.mot``: the ground reaction force of each foot in N with
OpenSim's ``ExternalLoads`` columns ``ground_force_{r,l}_v{x,y,z}``,
``ground_force_{r,l}_p{x,y,z}`` (point of application, m) and
``ground_torque_{r,l}_{x,y,z}`` (zero); x forward, y up, z right.  The point
is the centroid of the foot's contact spheres (from the model's MuJoCo view
on the stored ``q``) projected on the ground: the centre of pressure is not
stored.  ``<name>_grf.xml`` is the matching ``ExternalLoads`` file (forces
expressed in ground, applied to the body that carries the foot's spheres).

Rotational and translational coordinates are told apart by the model's
MuJoCo joints (hinge or slide): a model without a MuJoCo view cannot be
exported.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paretogait.errors import InputError

__all__ = ["export_opensim", "write_mot"]


def write_mot(path: Path, name: str, columns: list[str], data: np.ndarray, *,
              in_degrees: bool) -> None:
    """An OpenSim storage file (tab-separated, header up to ``endheader``)."""
    n, m = data.shape
    if m != len(columns):
        raise ValueError("columns and data disagree")
    lines = [name, "version=1", f"nRows={n}", f"nColumns={m}",
             f"inDegrees={'yes' if in_degrees else 'no'}", "endheader", "\t".join(columns)]
    lines += ["\t".join(f"{v:.10g}" for v in row) for row in data]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def _external_loads(grf_file: str, bodies: dict[str, str]) -> str:
    forces = []
    for side, body in bodies.items():
        forces.append(f"""      <ExternalForce name="grf_{side}">
        <applied_to_body>{body}</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>ground</point_expressed_in_body>
        <force_identifier>ground_force_{side}_v</force_identifier>
        <point_identifier>ground_force_{side}_p</point_identifier>
        <torque_identifier>ground_torque_{side}_</torque_identifier>
        <data_source_name>Unassigned</data_source_name>
      </ExternalForce>""")
    return ("<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n"
            "  <ExternalLoads name=\"externalloads\">\n    <objects>\n" + "\n".join(forces)
            + "\n    </objects>\n    <groups />\n"
            f"    <datafile>{grf_file}</datafile>\n  </ExternalLoads>\n</OpenSimDocument>\n")


def export_opensim(study: str | Path, out: str | Path, *, eval_id: int | None = None,
                   force: bool = False) -> dict[str, Path]:
    """Write the motion and GRF ``.mot`` files (and the ``ExternalLoads`` XML) of one evaluation."""
    import mujoco

    from paretogait.analysis import best_eval_id, gait_figures, open_context
    from paretogait.storage import open_study

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--opensim {out} is a file, not a folder")
    stored = open_study(study)
    ctx = open_context(stored)
    if eval_id is None:
        eval_id = best_eval_id(stored)
        if eval_id is None:
            raise InputError(f"{study}: no COMPLETE evaluation to export")
    traj = ctx.trajectory(int(eval_id))
    model = ctx.model
    if "mujoco" not in getattr(model, "capabilities", frozenset()) or "q" not in traj.cycle:
        raise InputError(
            f"{study}: model {model.plugin_name!r} has no MuJoCo view with generalized "
            f"coordinates q: nothing to export to OpenSim"
        )
    stem = f"{stored.attrs['study_name']}_eval{eval_id}"
    names = {"motion": out / f"{stem}_motion.mot", "grf": out / f"{stem}_grf.mot",
             "loads": out / f"{stem}_grf.xml"}
    if not force:
        clash = [p.name for p in names.values() if p.exists()]
        if clash:
            raise InputError(f"{out} already holds {', '.join(clash)}; pass --force to overwrite")
    view = model.mujoco_view()
    m = view.model
    percent = np.asarray(traj.percent, dtype=float)
    stride = gait_figures(ctx, int(eval_id))["stride_time"]
    if not np.isfinite(stride) or stride <= 0:
        raise InputError(f"{study}: evaluation {eval_id} has no stride time to put on the motion")
    time = percent / 100.0 * stride
    labels = list(traj.labels["q"])
    q = np.asarray(traj.cycle["q"], dtype=float)
    cols, data = ["time"], [time]
    for i, c in enumerate(labels):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, c)
        hinge = jid >= 0 and m.jnt_type[jid] == mujoco.mjtJoint.mjJNT_HINGE
        cols.append(c)
        data.append(np.degrees(q[i]) if hinge else q[i])
    out.mkdir(parents=True, exist_ok=True)
    write_mot(names["motion"], f"{stem}_motion", cols, np.array(data).T, in_degrees=True)

    # ground reaction forces and their point of application
    d = mujoco.MjData(m)
    spheres = {side: [g for g, s in view.sphere_side.items() if s == side] for side in ("r", "l")}
    points = {side: np.zeros((percent.size, 3)) for side in spheres}
    nq = len(view.params.coordinates)
    for k in range(percent.size):
        qq = np.zeros(nq)
        for i, c in enumerate(labels):
            qq[view.params.coordinate_index(c)] = q[i, k]
        d.qpos[:] = view.q_to_qpos(qq)
        mujoco.mj_kinematics(m, d)
        for side, gs in spheres.items():
            if gs:
                points[side][k, 0] = float(np.mean([d.geom_xpos[g][0] for g in gs]))
    gcols, gdata = ["time"], [time]
    bodies = {}
    for side in ("r", "l"):
        sig = f"grf_{side}"
        f = np.asarray(traj.cycle[sig], dtype=float) if sig in traj.cycle else np.zeros((2, percent.size))
        gcols += [f"ground_force_{side}_v{a}" for a in "xyz"]
        gdata += [f[0], f[1], np.zeros(percent.size)]
        gcols += [f"ground_force_{side}_p{a}" for a in "xyz"]
        gdata += [points[side][:, 0], np.zeros(percent.size), np.zeros(percent.size)]
        gcols += [f"ground_torque_{side}_{a}" for a in "xyz"]
        gdata += [np.zeros(percent.size)] * 3
        if spheres[side]:
            bodies[side] = m.body(int(m.geom_bodyid[spheres[side][0]])).name
    write_mot(names["grf"], f"{stem}_grf", gcols, np.array(gdata).T, in_degrees=False)
    names["loads"].write_text(_external_loads(names["grf"].name, bodies), encoding="utf-8")
    return names
