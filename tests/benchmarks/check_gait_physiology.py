"""Does the predicted gait look like human gait?  (issues 4 and 12, "what must hold")

Prints every figure of the walking and running criteria for both lower levels:

* collocation (``paretogait_plugins.solvers.collocation.physiology``, issue 4, and
  ``paretogait.physiology``, issue 12) for the solves that
  ``tests/solvers/test_gait_physiology.py`` asserts (walking also with the
  GRF-excess penalty, ``grf_penalty = 10`` above 1.4 BW): the solver settings, model,
  objectives and reference of ``studies/walking_collocation.toml`` and
  ``studies/running_collocation.toml``, equal weights, weighted Chebyshev, the
  fixed anchors of that test; running is compared with Hamner 2013 at 4 m/s
  (the study's reference is 3 m/s; the issue allows either);
* collocation walking with the Falisse 2019 foot contact
  (``studies/walking_falisse_contact.toml``, same anchors; reported, not in the exit status),
  and with toes, compliant tendons, that foot, its sole level at -4 deg and the GRF
  penalty (``studies/walking_toes_compliant_falisse_sole.toml``, same anchors, reported;
  ``tests/solvers/test_sole_physiology.py`` asserts the criteria it meets), the same with
  the joint-acceleration term at 0.01 (``studies/walking_toes_compliant_falisse_sole_qdd.toml``,
  its own anchors, reported; ``tests/solvers/test_qdd_physiology.py`` asserts them), Falisse et
  al. 2019's cost function on that model (``studies/walking_falisse2019_cost.toml``, its fixed
  normalisation, reported), Falisse et al. 2019's formulation (that cost with their acceleration
  scales and pelvis-tilt bounds, ``studies/walking_falisse2019_formulation.toml``, its fixed
  normalisation, reported; ``tests/solvers/test_falisse_formulation_physiology.py`` asserts it), and running
  with the same model (``studies/running_toes_compliant_falisse_sole.toml``, the running
  anchors, reported; ``tests/solvers/test_running_physiology.py`` asserts its own-anchors
  prediction); and the hierarchical studies' bests on Falisse's formulation
  (``studies/walking_hierarchical_falisse2019_formulation.toml``, its ``_knee_stop``
  variant and that one's ``_stiff`` variant on the stiffer foot), solved at their weights
  warm-started from their stored solutions (``data/solutions``; reported;
  ``tests/solvers/test_falisse_formulation_hierarchical_physiology.py``,
  ``test_falisse_formulation_knee_stop_physiology.py`` and its ``_stiff`` twin assert them); and running from the
  stored deep-swing-knee optimum of that running problem
  (``studies/running_toes_compliant_falisse_sole_swing_start.toml`` and its ``_tilt_`` variant
  with Falisse et al. 2019's pelvis-tilt rule, their solution files;
  ``tests/solvers/test_running_swing_start_physiology.py`` and
  ``test_running_tilt_swing_start_physiology.py`` assert them);
* reflex (issue 12): 10 s simulations of the stored designs of
  ``studies/walking_reflex.toml``, ``studies/walking_reflex_falisse_contact.toml``,
  ``studies/walking_reflex_knee_stop.toml``, ``studies/running_reflex.toml`` and
  ``studies/running_reflex_knee_stop.toml`` (their ``initial`` design), raw samples
  of the simulation step after the first second, and the shape of the last cycle.

Exits 1 when an issue-4 criterion fails (issue-12 criteria are reported,
docs/physiology.md lists which hold).

Run: ``taskset -c 1 env OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python tests/benchmarks/check_gait_physiology.py [--no-reflex]``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "solvers"))

from paretogait_plugins.solvers.collocation.physiology import (
    gait_figures,
    running_checks,
    walking_checks,
)
from stored_solutions import stored_prediction
from test_gait_physiology import NADIR, RUN_NADIR, RUN_UTOPIA, UTOPIA, solve_study
from test_qdd_physiology import QDD_NADIR, QDD_UTOPIA

from paretogait.physiology import (
    human_figures,
    reflex_criteria,
    run_figures,
    running_criteria,
    walking_criteria,
)


def _print(checks) -> int:
    failed = 0
    for what, ok, value in checks:
        print(f"  {'ok  ' if ok else 'FAIL'} {what}: {value}")
        failed += not ok
    return failed


def collocation() -> bool:
    from paretogait.testing import shared_data_or_skip

    data = shared_data_or_skip()
    refs = {"walking_collocation.toml": data / "falisse2019" / "tidy_falisse2019.csv",
            "walking_falisse_contact.toml": data / "falisse2019" / "tidy_falisse2019.csv",
            "walking_toes_compliant_falisse_sole.toml": data / "falisse2019" / "tidy_falisse2019.csv",
            "walking_toes_compliant_falisse_sole_qdd.toml": data / "falisse2019" / "tidy_falisse2019.csv",
            "walking_falisse2019_cost.toml": data / "falisse2019" / "tidy_falisse2019.csv",
            "walking_falisse2019_formulation.toml": data / "falisse2019" / "tidy_falisse2019.csv",
            "running_collocation.toml": data / "hamner2013" / "tidy_hamner2013_4ms.csv",
            "running_toes_compliant_falisse_sole.toml": data / "hamner2013" / "tidy_hamner2013_4ms.csv"}
    ok_all = True
    penalty = {"grf_penalty": 10.0, "grf_limit": 1.4}
    # (study, issue-4 checks, issue-12 criteria, anchors, solver settings, counts in the exit status);
    # the Falisse 2019 contact (docs/physiology.md, fal19) is reported only: its spheres sink beyond issue 4's 2 cm
    for study, checks, human, norm, extra, counted in (
            ("walking_collocation.toml", walking_checks, walking_criteria, (UTOPIA, NADIR), {}, True),
            ("walking_collocation.toml", walking_checks, walking_criteria, (UTOPIA, NADIR), penalty, True),
            ("walking_falisse_contact.toml", walking_checks, walking_criteria, (UTOPIA, NADIR), {}, False),
            # toes + compliant tendons + Falisse foot + the sole at -4 deg + GRF penalty (docs: ffa4_tcf19_pen10)
            ("walking_toes_compliant_falisse_sole.toml", walking_checks, walking_criteria, (UTOPIA, NADIR), {},
             False),
            # the same with the joint-acceleration term at 0.01, its own anchors (tests/solvers/test_qdd_physiology.py)
            ("walking_toes_compliant_falisse_sole_qdd.toml", walking_checks, walking_criteria,
             (QDD_UTOPIA, QDD_NADIR), {}, False),
            # Falisse et al. 2019's cost function, the study's own fixed normalisation (no anchors given)
            ("walking_falisse2019_cost.toml", walking_checks, walking_criteria, (), {}, False),
            # with their acceleration scales and pelvis-tilt bounds (tests/solvers/test_falisse_formulation_physiology.py)
            ("walking_falisse2019_formulation.toml", walking_checks, walking_criteria, (), {}, False),
            ("running_collocation.toml", running_checks, running_criteria, (RUN_UTOPIA, RUN_NADIR), {}, True),
            # toes + compliant tendons + Falisse foot + the sole at -4 deg (docs: run_ffa4_tcf19)
            ("running_toes_compliant_falisse_sole.toml", running_checks, running_criteria,
             (RUN_UTOPIA, RUN_NADIR), {}, False)):
        t0 = time.perf_counter()
        model, res = solve_study(study, *norm, **extra)
        label = f"{study}{' with ' + str(extra) if extra else ''}"
        ok_all &= _report(label, study, model, res, time.perf_counter() - t0, checks, human, refs[study]) \
            or not counted
    # the hierarchical studies' bests, from their stored solutions (data/solutions; the studies'
    # own predictions, which only their searches reach)
    for study, solution in STORED.items():
        t0 = time.perf_counter()
        stored, built, res = stored_prediction(study, solution)
        stored.check_token(built.anchor_token, study)
        model = built.model
        running = "running" in study
        _report(f"{study}, evaluation from {solution}", study, model, res, time.perf_counter() - t0,
                running_checks if running else walking_checks, running_criteria if running else walking_criteria,
                data / "hamner2013" / "tidy_hamner2013_4ms.csv" if running
                else data / "falisse2019" / "tidy_falisse2019.csv")
    return ok_all


#: study -> a stored solution of its problem in data/solutions (warm-started at its weights): the
#: hierarchical studies' bests, and the running study solved from its deep-swing-knee optimum
STORED = {"walking_hierarchical_falisse2019_formulation.toml":
          "walking_hierarchical_falisse2019_formulation_best.npz",
          "walking_hierarchical_falisse2019_formulation_knee_stop.toml":
          "walking_hierarchical_falisse2019_formulation_knee_stop_best.npz",
          "walking_hierarchical_falisse2019_formulation_knee_stop_stiff.toml":
          "walking_hierarchical_falisse2019_formulation_knee_stop_stiff_best.npz",
          "running_toes_compliant_falisse_sole_swing_start.toml":
          "running_toes_compliant_falisse_sole_swing_start.npz",
          "running_toes_compliant_falisse_sole_tilt_swing_start.toml":
          "running_toes_compliant_falisse_sole_tilt_swing_start.npz"}


def _report(label: str, study: str, model, res, wall: float, checks, human, ref: Path) -> bool:
    """Print one solve's issue-4 checks and issue-12 criteria; True when the issue-4 checks hold."""
    from paretogait.reference import load_reference

    print(f"{label}: {res.state} {res.status}, {res.iterations} iterations, "
          f"{wall:.1f} s (IPOPT {res.info.get('t_solver', float('nan')):.1f} s)")
    if res.state != "COMPLETE":
        return False
    g = gait_figures(model, res.trajectory)
    print(f"  half cycle {res.info['half_cycle_duration']:.3f} s; GRF peaks "
          f"{[round(p, 3) for p in g['peaks_bw']]} BW at {g['peak_percent']} %; stance "
          f"{g['stance_fraction']:.3f}; flight {g['flight_fraction']:.2f}; swing knee flexion "
          f"{g['knee_swing_flexion_deg']:.1f} deg; deepest sphere {100 * g['max_penetration']:.2f} cm")
    print(" issue 4:")
    failed = _print(checks(g))
    h = human_figures(model, res.trajectory, load_reference(ref))
    print(f" issue 12 (against {ref.name}; half cycle {res.info['half_cycle_duration']:.3f} s, "
          f"bounds {load_duration(study)}):")
    if human is running_criteria:
        _print(running_criteria(h, half_cycle=float(res.info["half_cycle_duration"]),
                                duration_bounds=tuple(load_duration(study))))
    else:
        _print(human(h))
    print("  R^2:", ", ".join(f"{q} {v:.2f}" for q, v in h["r2"].items()))
    print("  dev:", ", ".join(f"{q} {v:.2f}" for q, v in h["dev"].items()))
    print(f"  pelvis tilt mean {h['pelvis_tilt_mean_deg']:.1f} deg "
          f"(reference {h.get('pelvis_tilt_ref_mean_deg', float('nan')):.1f})")
    return failed == 0


def load_duration(study: str) -> list[float]:
    from paretogait.config import load_study_file

    return list(load_study_file(ROOT / "studies" / study).solver.params.get("duration", []))


def reflex() -> None:
    import numpy as np
    from test_reflex_designs import half_speeds, simulate_design

    from paretogait.config import load_study_file
    from paretogait.reference import load_reference
    from paretogait.testing import shared_data_or_skip

    data = shared_data_or_skip()
    for study, running, ref in (("walking_reflex.toml", False, data / "falisse2019" / "tidy_falisse2019.csv"),
                                ("walking_reflex_falisse_contact.toml", False,
                                 data / "falisse2019" / "tidy_falisse2019.csv"),
                                ("walking_reflex_knee_stop.toml", False, data / "falisse2019" / "tidy_falisse2019.csv"),
                                ("running_reflex.toml", True, data / "hamner2013" / "tidy_hamner2013_4ms.csv"),
                                ("running_reflex_knee_stop.toml", True,
                                 data / "hamner2013" / "tidy_hamner2013_4ms.csv")):
        spec = load_study_file(ROOT / "studies" / study)
        design = Path(spec.solver.params["initial"]).name
        t0 = time.perf_counter()
        res, _, v = simulate_design(study, design)
        print(f"{study} ({design}): {res.status}, {res.time_reached:.1f} s simulated in "
              f"{time.perf_counter() - t0:.1f} s")
        if res.time_reached < 2.0:  # a fall in the first seconds (the calibrated contact: docs/physiology.md)
            print(f"  FAIL walks 10 s: {getattr(res, 'message', res.status)}")
            continue
        model = _model(study)
        g = run_figures(model, res.time, res.q, res.coordinate_names, res.grf_r, res.grf_l)
        tilt = float(np.mean(load_reference(ref).get("pelvis_tilt").mean)) if running else None  # deg
        _print(reflex_criteria(g, running=running, speeds=half_speeds(res), target=v, ref_tilt_mean_deg=tilt))
        print(f"  knee {-g['knee_flexion_max_deg']:.1f} .. {g['knee_max_deg']:+.1f} deg; "
              f"pelvis tilt mean {g['pelvis_tilt_mean_deg']:.1f} deg")
        _print_shape(model, res, ref, spec.solver.params.get("contact_threshold", 20.0))


def _print_shape(model, res, ref: Path, threshold: float) -> None:
    """The shape of a reflex design's last full cycle against the reference (R^2, dev, humps), and its
    raw flight: the criteria above are extremes, the shape says whether the gait looks human."""
    import numpy as np
    from paretogait_plugins.solvers.reflex.record import (
        raw_flight_fraction,
        trajectory_from_simulation,
    )

    from paretogait.reference import load_reference

    traj, _ = trajectory_from_simulation(model, res, record_every=1)
    h = human_figures(model, traj, load_reference(ref))
    r2 = h["r2"]
    keep = res.time >= res.time[0] + 1.0
    off = raw_flight_fraction(res.grf_r[keep, 1], res.grf_l[keep, 1], threshold)
    print(f"  shape (last cycle): R^2 hip / knee / ankle {r2['hip_flexion']:.2f} / {r2['knee_angle']:.2f} / "
          f"{r2['ankle_angle']:.2f}, vGRF {r2['grf_vertical']:.2f}; dev_ja {h['dev_ja']:.2f}, "
          f"dev_grf {h['dev_grf']:.2f}; humps {np.round(h['grf_peaks_bw'], 2).tolist()} BW at "
          f"{np.round(h['grf_peak_percent']).astype(int).tolist()} %; knee loading flexion "
          f"{h['knee_loading_flexion_deg']:.1f}, swing {h['knee_swing_flexion_deg']:.1f} deg; "
          f"both feet off (raw, after 1 s) {off:.3f} of the time")


def _model(study: str):
    from paretogait.config import load_study_file
    from paretogait.runner import build_study

    return build_study(load_study_file(ROOT / "studies" / study)).problem.model


def main() -> int:
    ok = collocation()
    if "--no-reflex" not in sys.argv:
        reflex()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
