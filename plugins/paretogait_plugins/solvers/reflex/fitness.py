"""The CMA-ES fitness of one candidate design vector (seed 001's objective, made explicit).

Seed 001: "minimise metabolic energy across muscle actuators, minimise
torque across joint actuators, and achieve a target speed without falling for
as long as possible".  Here, for a simulation of ``duration`` T that stopped
at ``t_end`` (T when it did not fall)::

    fitness = fall_penalty  * (1 - t_end / T)
            + speed_penalty * mean over the two halves of the run of ((v_half - v_target) / v_target)^2
            + effort_weight * S(J~, w)
            + limit_penalty * mean over the run of sum_knees ([knee_angle - knee_limit]+ / 0.1 rad)^2
            + grf_penalty   * mean over the run of sum_feet [F_vertical / body weight - grf_limit]+
            + step_penalty  * [min_heel_strikes - n_heel_strikes]+ / min_heel_strikes
            + grf_peak_penalty * sum over both feet's contacts of [peak F_vertical / BW - grf_peak_limit]+ / T
            + knee_flexion_penalty * mean over both knees' strides of ([min_knee_flexion - stride max flexion]+ / 0.1 rad)^2
            + knee_peak_penalty * mean over both knees' strides of ([stride max knee_angle - knee_limit]+ / 0.1 rad)^2
            + stride_penalty * mean over both feet's strides of (out_of([stance_min, stance_max], stance fraction) / 0.1)^2
                                                              + (out_of([cycle_min, cycle_max], duration) / 0.1 s)^2
            + flight_penalty * fraction of the run's samples with both feet's vertical GRF <= contact_threshold

``v_half`` is the mean forward pelvis speed over each half of the simulated
interval (so that a run cannot reach the mean speed by speeding up and then
slowing down), ``J`` the objectives of the study evaluated on the simulated
trajectory (the same plugins collocation uses, integrated over the whole run
and divided by the distance travelled), ``J~`` normalised by the study's
normalisation and ``S`` the study's scalarisation with the weights ``w``.
(plus ``track_weight x`` :func:`tracking_error`, the RMS deviation in rad of
the last full cycle's joint angles from a gait reference's cycle, for a
shaping stage started from a collocation prediction (:mod:`.reference`); off
by default.)  The last term is SCONE's joint-limit measure (Geijtenbeek 2019: gait, effort
and joint-limit measures, hand-weighted) applied to knee hyperextension:
``knee_angle`` above ``knee_limit`` (rad; 0 = straight, positive = extension)
costs 1 per (0.1 rad)^2 of mean squared excess; off by default
(``limit_penalty = 0``).  The GRF term is SCONE's ground-reaction-force
measure (``MeasureGait10Grf.scone``: vertical GRF above 1.4 BW, "abs" mode,
weight 10): the time mean of each foot's excess in body weights; off by
default.  The step term counts the right foot's heel strikes
(:func:`.record.heel_strikes`) of the run: a design that completes the run
at the right speed while shuffling (its feet never unloading, one or two
heel strikes in 10 s) scores worse than one that walks; off by default.
The four terms after it are project choices (not in seed 001 or SCONE), aimed at
issue 12's reflex-walking criteria, which bound the *peak* GRF and ask for
a swing knee flexion: SCONE's time-mean GRF excess hardly sees a 10 ms impact
spike, so ``grf_peak_penalty`` charges every contact (a foot's debounced
contact period, :func:`.record.contact_mask`) the excess of its peak over
``grf_peak_limit`` (BW), summed and divided by the duration (so more spiky
contacts cost more, not less); ``knee_flexion_penalty`` charges every stride
of each knee (heel strike to the next heel strike of the same foot; the whole
run when a foot has fewer than two) the squared shortfall of its largest
flexion below ``min_knee_flexion`` (rad), per (0.1 rad)^2, averaged, and
``knee_peak_penalty`` the squared excess of its largest extension over
``knee_limit`` (the limit term's mean sees a short lock at the stop little;
the criterion bounds the maximum); ``stride_penalty`` charges every stride
whose stance fraction (the foot's debounced contact) or duration lies outside
``[stance_min, stance_max]`` / ``[cycle_min, cycle_max]`` s (defaults: the
stored walking designs' test, 0.5-0.8 and 0.8-1.6 s), so that a swing foot
scuffing the ground (each scuff a short "stride") does not pass for steps;
all four off by default.  ``flight_penalty`` (off by default) charges the
fraction of the run in which neither foot touches the ground, on the raw
samples: a walk has no flight phase, and the debounced contact of the
stride terms (which fills off-gaps under 50 ms, for MuJoCo's contact
chatter) hides the 20-40 ms hops of a bouncing stance.  With ``robust_perturbation = p > 0`` a design is also simulated from its
initial state with the forward velocity scaled by ``1 - p`` and ``1 + p``,
and its fitness is the mean of the three (its other figures are those of the
nominal run): a design that survives only from exactly its own start scores
worse, which smooths the landscape CMA-ES climbs.  A run that falls in its first 0.5 s, or travels less than 0.1 m, gets
``S = effort_cap`` (its objectives per distance are meaningless).  A
numerical failure (NaN, MuJoCo warning, exception) scores like a fall at
the time it happened.  The defaults give falling the largest weight, then the
speed, then the effort, as in seed 001's ordering.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["CandidateScore", "Evaluator", "FitnessSettings"]


@dataclass(frozen=True)
class FitnessSettings:
    speed: float
    duration: float = 10.0
    timestep: float = 0.002
    fall_penalty: float = 100.0
    speed_penalty: float = 10.0
    effort_weight: float = 1.0
    effort_cap: float = 10.0
    limit_penalty: float = 0.0
    knee_limit: float = 0.0
    grf_penalty: float = 0.0
    grf_limit: float = 1.4
    step_penalty: float = 0.0
    min_heel_strikes: int = 0
    grf_peak_penalty: float = 0.0
    grf_peak_limit: float = 1.5
    knee_flexion_penalty: float = 0.0
    min_knee_flexion: float = 0.87
    knee_peak_penalty: float = 0.0
    stride_penalty: float = 0.0
    stance_min: float = 0.5
    stance_max: float = 0.8
    cycle_min: float = 0.8
    cycle_max: float = 1.6
    flight_penalty: float = 0.0
    robust_perturbation: float = 0.0
    min_pelvis_height: float = 0.6
    max_trunk_angle: float = 1.0
    record_every: int = 5
    contact_threshold: float = 20.0
    #: a gait reference's heel-strike state the design's initial state offsets (:mod:`.reference`)
    base_state: dict | None = None
    #: tracking term (shaping stage): weight x RMS (rad) of the last cycle's joint angles - track_cycle
    track_weight: float = 0.0
    track_cycle: dict | None = None


@dataclass
class CandidateScore:
    fitness: float
    status: str
    time_reached: float
    speed_first: float
    speed_second: float
    effort: float
    J: np.ndarray = field(default_factory=lambda: np.array([]))
    message: str = ""
    #: right-foot heel strikes of the run (:func:`.record.heel_strikes`)
    heel_strikes: int = 0
    #: largest vertical GRF of either foot over the run (body weights)
    peak_grf_bw: float = float("nan")


#: tracking error (rad) of a run without a full cycle
TRACK_CAP = 1.0


def tracking_error(traj: Any, cycle: dict | None) -> float:
    """RMS (rad) over the tracked joint angles and the 101 points of the last full cycle.

    ``traj.cycle["q"]``: the simulated cycle, 0-100 % from right heel strike
    (:func:`.record.trajectory_from_simulation`); ``cycle``: coordinate ->
    reference angles at the same 101 points.  ``TRACK_CAP`` without a cycle.
    """
    if not cycle or not getattr(traj, "cycle", None) or "q" not in traj.cycle:
        return TRACK_CAP
    names = list(traj.labels["q"])
    qc = np.asarray(traj.cycle["q"], dtype=float)
    err = [qc[names.index(c)] - np.asarray(ref, dtype=float) for c, ref in cycle.items()]
    return min(float(np.sqrt(np.mean(np.square(err)))), TRACK_CAP)


class Evaluator:
    """Scores design vectors: simulation + objectives + scalarisation (one per worker process).

    ``problem``: the study's :class:`~paretogait.interfaces.Problem` (model,
    objectives, scalarisation, normalisation); ``w`` the weights.
    """

    def __init__(self, problem: Any, settings: FitnessSettings, design: Any) -> None:
        from .controller import ReflexController
        from .simulate import ReflexSimulation

        self.problem = problem
        self.settings = settings
        self.design = design
        self.sim = ReflexSimulation(problem.model, timestep=settings.timestep)
        # one controller, re-parametrised per design (its tables are rebuilt by set_params)
        self.controller = ReflexController.for_model(
            problem.model, timestep=self.sim.timestep, **design.controller_options
        )

    def simulate(self, x: np.ndarray, *, speed_scale: float = 1.0) -> Any:
        """Simulate design ``x`` (its initial forward velocity times ``speed_scale``)."""
        s = self.settings
        d = self.design
        ctrl = self.controller
        ctrl.set_params(d.controller_params(x))
        ctrl.target_speed = s.speed  # the foot-placement feedback regulates towards the study's speed
        state = d.initial_state(x, s.speed, s.base_state)
        if speed_scale != 1.0:
            state["qdot"] = state["qdot"].copy()
            lay = self.problem.model.layout()
            state["qdot"][lay.index(lay.base.forward)] *= speed_scale
        return self.sim.run(
            ctrl,
            duration=s.duration,
            initial_state=state,
            min_pelvis_height=s.min_pelvis_height,
            max_trunk_angle=s.max_trunk_angle,
        )

    def objectives(self, res: Any, *, all_signals: bool = False) -> tuple[np.ndarray, Any, dict[str, float]]:
        """Raw objective vector ``J``, the trajectory and its gait figures.

        Only the signals the objectives read are computed unless ``all_signals``.
        """
        from .record import FastSignals, trajectory_from_simulation

        fn = None
        if not all_signals:
            if getattr(self, "_signals_fn", None) is None:
                need = {n for obj in self.problem.objectives for n in obj.required_signals()}
                if self.settings.track_weight > 0:
                    need.add("q")  # the tracking term reads the joint angles of the last cycle
                need = tuple(sorted(need))
                self._signals_fn = FastSignals(self.problem.model, need)
            fn = self._signals_fn
        traj, figures = trajectory_from_simulation(
            self.problem.model, res, record_every=self.settings.record_every,
            contact_threshold=self.settings.contact_threshold, signals=fn,
        )
        J = np.array([obj.evaluate(traj) for obj in self.problem.objectives], dtype=float)
        return J, traj, figures

    def score(self, x: np.ndarray, w: np.ndarray) -> CandidateScore:
        s = self.settings
        nominal = self._score_run(self.simulate(x), w)
        if s.robust_perturbation <= 0:
            return nominal
        others = [self._score_run(self.simulate(x, speed_scale=1.0 + sign * s.robust_perturbation), w)
                  for sign in (-1.0, 1.0)]
        nominal.fitness = float(np.mean([nominal.fitness] + [o.fitness for o in others]))
        return nominal

    def _score_run(self, res: Any, w: np.ndarray) -> CandidateScore:
        s = self.settings
        t_end = res.time_reached
        q = res.q
        lay = self.problem.model.layout()
        i_tx = lay.index(lay.base.forward)
        n = len(res.time)
        v1 = v2 = 0.0
        if n >= 4:
            h = n // 2
            dt = self.sim.timestep
            v1 = (q[h, i_tx] - q[0, i_tx]) / (h * dt)
            v2 = (q[n - 1, i_tx] - q[h, i_tx]) / ((n - 1 - h) * dt)
        speed_err = 0.5 * (((v1 - s.speed) / s.speed) ** 2 + ((v2 - s.speed) / s.speed) ** 2)
        J = np.full(len(self.problem.objectives), np.nan)
        effort = s.effort_cap
        tracking = TRACK_CAP
        if t_end >= 0.5 and res.distance > 0.1:
            try:
                J, traj, _ = self.objectives(res)
                if s.track_weight > 0:
                    tracking = tracking_error(traj, s.track_cycle)
                Jn = np.asarray(self.problem.normalization.apply(J), dtype=float)
                val = float(self.problem.scalarization.value(Jn, w))
                if np.isfinite(val):
                    effort = min(val, s.effort_cap)
            except Exception:  # noqa: BLE001 - a candidate that cannot be scored is capped, not fatal
                effort = s.effort_cap
        limit = 0.0
        if s.limit_penalty > 0 and n:
            for c in (side.coordinates["knee"] for side in lay.sides):
                ex = np.maximum(q[:, res.coordinate_names.index(c)] - s.knee_limit, 0.0) / 0.1
                limit += float(np.mean(ex * ex))
        grf, peak, n_hs = self._contact_terms(res)
        fitness = (s.fall_penalty * (1.0 - t_end / s.duration) + s.speed_penalty * speed_err
                   + s.effort_weight * effort + s.limit_penalty * limit + s.grf_penalty * grf)
        if s.flight_penalty > 0 and n:
            from .record import raw_flight_fraction

            fitness += s.flight_penalty * raw_flight_fraction(res.grf_r[:, 1], res.grf_l[:, 1], s.contact_threshold)
        if s.step_penalty > 0 and s.min_heel_strikes > 0:
            fitness += s.step_penalty * max(s.min_heel_strikes - n_hs, 0) / s.min_heel_strikes
        if s.grf_peak_penalty > 0 or s.knee_flexion_penalty > 0 or s.knee_peak_penalty > 0 or s.stride_penalty > 0:
            peaks, flex, ext, strides = self._stride_terms(res)
            fitness += (s.grf_peak_penalty * peaks + s.knee_flexion_penalty * flex + s.knee_peak_penalty * ext
                        + s.stride_penalty * strides)
        if s.track_weight > 0:
            fitness += s.track_weight * tracking
        if not np.isfinite(fitness):
            fitness = s.fall_penalty + s.speed_penalty * 100.0 + s.effort_weight * s.effort_cap
        return CandidateScore(float(fitness), res.status, float(t_end), float(v1), float(v2), float(effort), J,
                              res.message, heel_strikes=n_hs, peak_grf_bw=peak)

    def _contact_terms(self, res: Any) -> tuple[float, float, int]:
        """Mean summed GRF excess over ``grf_limit`` (BW), the peak vertical GRF (BW), right heel strikes."""
        from .record import heel_strikes

        s = self.settings
        if len(res.time) < 2:
            return 0.0, float("nan"), 0
        fy = np.stack([res.grf_r[:, 1], res.grf_l[:, 1]]) / float(self.problem.model.weight)
        excess = float(np.mean(np.maximum(fy - s.grf_limit, 0.0).sum(axis=0)))
        n_hs = int(heel_strikes(res.time, res.grf_r[:, 1], s.contact_threshold).size)
        return excess, float(fy.max()), n_hs

    def _stride_terms(self, res: Any) -> tuple[float, float, float, float]:
        """Summed contact-peak GRF excess (BW) per simulated second; the mean squared stride knee-flexion
        shortfall and knee-extension excess (per (0.1 rad)^2); the mean squared stride stance-fraction and
        duration excursions (per 0.1 and (0.1 s)^2)."""
        from .record import contact_mask, heel_strikes

        s = self.settings
        if len(res.time) < 2:
            return 0.0, 0.0, 0.0, 0.0
        lay = self.problem.model.layout()
        t = np.asarray(res.time, dtype=float)
        bw = float(self.problem.model.weight)
        peaks = 0.0
        short: list[float] = []
        over: list[float] = []
        bad: list[float] = []
        for side, grf in zip(lay.sides, (res.grf_r, res.grf_l)):
            fy = np.asarray(grf[:, 1], dtype=float)
            on = contact_mask(t, fy, s.contact_threshold)
            edges = np.flatnonzero(np.diff(np.concatenate(([0], on.astype(np.int8), [0]))))
            for a, b in zip(edges[::2], edges[1::2]):
                peaks += max(float(fy[a:b].max()) / bw - s.grf_peak_limit, 0.0)
            flexion = -np.asarray(res.q[:, res.coordinate_names.index(side.coordinates["knee"])], dtype=float)
            hs = np.searchsorted(t, heel_strikes(t, fy, s.contact_threshold, on=on))
            spans = list(itertools.pairwise(hs)) if hs.size >= 2 else [(0, len(t))]
            short += [max(s.min_knee_flexion - float(flexion[a:b].max()), 0.0) / 0.1 for a, b in spans]
            over += [max(-float(flexion[a:b].min()) - s.knee_limit, 0.0) / 0.1 for a, b in spans]
            for a, b in spans:
                st, dur = float(on[a:b].mean()), float(t[b - 1] - t[a])
                bad.append((max(s.stance_min - st, 0.0) + max(st - s.stance_max, 0.0)) ** 2 / 0.01
                           + (max(s.cycle_min - dur, 0.0) + max(dur - s.cycle_max, 0.0)) ** 2 / 0.01)
        return (peaks / s.duration, float(np.mean(np.square(short))), float(np.mean(np.square(over))),
                float(np.mean(bad)))
