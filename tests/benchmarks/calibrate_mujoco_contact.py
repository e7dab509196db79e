"""Fit the MuJoCo contact of a gait2d contact model to its CasADi contact law (run on demand).

    python tests/benchmarks/calibrate_mujoco_contact.py [falisse2019 | falisse2019_stiff]

The CasADi view's smooth Hunt-Crossley sphere (``contact.py``) carries, at
depth ``r`` and rest, ``F_H(r)``; MuJoCo's soft contact, with the calibrated
``solref`` of ``mjcf_view`` (direct form scaled by the sphere body's
``body_invweight0``), carries ``stiffness imp(r)^2 r / (1 - imp(r))`` with
``imp`` MuJoCo's ``solimp`` sigmoid.  This script fits ``stiffness`` and
``solimp`` (least squares on log F over 2-25 mm, the depths of standing and
walking), then ``damping`` so that a rigid flat-footed body (the studies'
subject, 62 kg, 1.70 m; ``contact_views``) dropped from 5, 10 and 20 mm loads
the ground alike in both views: the least mean RMS difference (BW) of the two
vertical-GRF curves over the 0.25 s after each touch-down (both aligned where
the force first exceeds 0.5 BW).  The Hunt-Crossley damping grows with the
force, MuJoCo's does not: no single value matches both the impact peak and the
rebound.  Where the RMS choice lets the body bounce off (the least GRF after the
peak below 0.4 BW in a drop; the stiff law of ``falisse2019_stiff``), the damping
is raised to the least value that keeps it on (bisection).  For ``falisse2019``
the RMS choice keeps it on, and MuJoCo's impact peak stays about 25 % below the
CasADi one (printed).  Prints the
``[contact_models.<name>.mujoco]`` lines and both views' forces.  The two views
are compared in ``tests/models/test_gait2d_contact.py``.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np
from scipy.optimize import least_squares, minimize_scalar

DROPS = (0.005, 0.010, 0.020)  # m: drop heights at which the damping is matched
DEPTHS = np.linspace(0.002, 0.025, 100)
LEAST_AFTER_PEAK = 0.4  # BW: the least vertical GRF after a drop's impact peak that counts as staying on


def hertz(r: np.ndarray, p: dict[str, float], radius: float) -> np.ndarray:
    """The CasADi view's elastic force of one sphere at depth ``r`` (contact.py, at rest)."""
    k = 0.5 * p["stiffness"] ** (2.0 / 3.0)
    cf, bd = p["constant_contact_force"], p["hertz_smoothing"]
    return (4.0 / 3.0) * k * np.sqrt(radius * k) * (r * r + cf) ** 0.75 * (0.5 + 0.5 * np.tanh(bd * r))


def impedance(r: np.ndarray, solimp: tuple[float, ...]) -> np.ndarray:
    """MuJoCo's ``solimp`` sigmoid (engine_core_constraint.c, getimpedance)."""
    dmin, dmax, width, mid, power = solimp
    x = np.clip(np.asarray(r, dtype=float) / width, 0.0, 1.0)
    y = np.where(x <= mid, x**power / mid ** (power - 1), 1 - (1 - x) ** power / (1 - mid) ** (power - 1))
    return dmin + y * (dmax - dmin)


def mujoco_static(r: np.ndarray, stiffness: float, solimp: tuple[float, ...]) -> np.ndarray:
    i = impedance(r, solimp)
    return stiffness * i * i * r / (1.0 - i)


def fit(p: dict[str, float], radius: float) -> tuple[float, tuple[float, ...]]:
    target = hertz(DEPTHS, p, radius)

    def res(x: np.ndarray) -> np.ndarray:
        return np.log(mujoco_static(DEPTHS, float(np.exp(x[0])), tuple(x[1:])) / target)

    best = None
    for x0 in ([np.log(1e6), 0.01, 0.2, 0.03, 0.5, 1.5], [np.log(1e5), 0.05, 0.5, 0.02, 0.3, 2.0],
               [np.log(1e7), 0.005, 0.1, 0.05, 0.5, 1.0]):
        r = least_squares(res, x0, bounds=([0, 1e-4, 1e-3, 1e-3, 0.01, 1.0], [40, 0.9, 0.95, 0.2, 0.99, 6.0]))
        if best is None or r.cost < best.cost:
            best = r
    return float(np.exp(best.x[0])), tuple(round(float(v), 6) for v in best.x[1:])


def drop_figures(name: str, mujoco_lines: dict[str, Any], heights: tuple[float, ...]) -> list[dict[str, float]]:
    """Per drop height: both views' peak vertical GRF, their least GRF after the peak (BW) and the RMS difference."""
    from paretogait_plugins.models.gait2d import Gait2D
    from paretogait_plugins.models.gait2d.contact_views import compare_drops, flat_stance

    model = Gait2D(body_mass=62.0, height=1.70, contact=name)
    model.parameters().mujoco.update(mujoco_lines)
    return compare_drops(model, flat_stance(model), heights)


def standing_depth(name: str) -> float:
    """The CasADi view's rest sinkage of the rigid flat-footed body (62 kg, 1.70 m)."""
    from paretogait_plugins.models.gait2d import Gait2D
    from paretogait_plugins.models.gait2d.contact_views import casadi_rest_depth, flat_stance

    model = Gait2D(body_mass=62.0, height=1.70, contact=name)
    return casadi_rest_depth(model, flat_stance(model))


def no_bounce_damping(name: str, lines: dict[str, Any], low: float, high: float = 15000.0) -> float:
    """The least damping (N s/m, >= ``low``) at which the MuJoCo body stays on the ground after every drop.

    Staying on: the least vertical GRF after the impact peak at least ``LEAST_AFTER_PEAK`` BW
    (the CasADi view's is 0.5-0.7 BW).  With a stiff law (falisse2019_stiff) the least-RMS damping
    lets the body bounce off from 10 and 20 mm; for falisse2019 it does not, and this returns ``low``.
    """
    def on_ground(damping: float) -> bool:
        return min(f["least_mujoco"] for f in drop_figures(name, {**lines, "damping": damping}, DROPS)) \
            >= LEAST_AFTER_PEAK

    if on_ground(low):
        return low
    if not on_ground(high):
        raise SystemExit(f"no damping up to {high} N s/m keeps the MuJoCo body on the ground")
    while high - low > 20.0:  # bisection: more damping, less rebound
        mid = 0.5 * (low + high)
        low, high = (low, mid) if on_ground(mid) else (mid, high)
    return high


def main() -> int:
    from paretogait_plugins.models.gait2d.model import default_parameter_file
    from paretogait_plugins.models.gait2d.parameters import contact_model_spec, read_toml

    name = sys.argv[1] if len(sys.argv) > 1 else "falisse2019"
    spec = contact_model_spec(read_toml(default_parameter_file()), name)
    radii = {float(s["radius"]) for s in spec["spheres"].values()}
    if len(radii) != 1:
        raise SystemExit("one MuJoCo calibration per contact model: its spheres must share one radius")
    radius = radii.pop()
    p = {k: float(v) for k, v in spec.items() if not isinstance(v, dict)}
    stiffness, solimp = fit(p, radius)
    lines: dict[str, Any] = {"cone": "elliptic", "impratio": 1.0, "solimp": list(solimp),
                             "stiffness": round(stiffness, 1)}

    def mismatch(damping: float) -> float:
        return float(np.mean([f["rms"] for f in drop_figures(name, {**lines, "damping": damping}, DROPS)]))

    best = minimize_scalar(mismatch, bounds=(200.0, 15000.0), method="bounded", options={"xatol": 20.0})
    lines["damping"] = round(no_bounce_damping(name, lines, float(best.x)), 1)  # the RMS choice, or more
    # friction: MuJoCo resists slow slip by damping * impratio * imp / (1 - imp) per sphere, the CasADi law by
    # F_N ((mu_d + 2 (mu_s - mu_d)) / v_t + mu_v); equal at the standing sinkage of the rigid body
    r_stand = standing_depth(name)
    i = float(impedance(np.array(r_stand), solimp))
    slope = float(hertz(np.array(r_stand), p, radius)) * (
        (p["dynamic_friction"] + 2.0 * (p["static_friction"] - p["dynamic_friction"])) / p["transition_velocity"]
        + p["viscous_friction"])
    lines["impratio"] = round(slope / (lines["damping"] * i / (1.0 - i)), 4)
    print(f"[contact_models.{name}.mujoco]")
    print('cone = "elliptic"')
    print(f"impratio = {lines['impratio']}  # standing sinkage {1000 * r_stand:.2f} mm")
    print(f"solimp = [{', '.join(repr(v) for v in solimp)}]")
    print(f"stiffness = {lines['stiffness']:.1f}")
    print(f"damping = {lines['damping']:.1f}")
    for r in (0.002, 0.005, 0.007, 0.010, 0.015, 0.020, 0.025):
        fh, fm = float(hertz(np.array(r), p, radius)), float(mujoco_static(np.array(r), stiffness, solimp))
        print(f"  depth {1000 * r:4.1f} mm: Hunt-Crossley {fh:7.1f} N, MuJoCo {fm:7.1f} N ({100 * (fm / fh - 1):+.1f} %)")
    for h, f in zip(DROPS, drop_figures(name, lines, DROPS)):
        print(f"  drop from {1000 * h:.0f} mm: peak vertical GRF CasADi {f['peak_casadi']:.2f} BW, MuJoCo "
              f"{f['peak_mujoco']:.2f} BW; least after the peak {f['least_casadi']:.2f} / {f['least_mujoco']:.2f} BW; "
              f"RMS difference {f['rms']:.2f} BW")
    return 0


if __name__ == "__main__":
    sys.exit(main())
