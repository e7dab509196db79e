"""Building a report folder (see ``docs/report.md`` for what it holds)."""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from paretogait.errors import InputError

__all__ = ["REPORT_FILES", "ReportResult", "build_report", "compare_report"]

#: Every file a report may write (checked before anything is written).
REPORT_FILES = (
    "report.html", "summary.json", "kinematics.png", "grf.png", "moments.png", "curves.png",
    "activations.png", "pareto_objectives.png", "pareto_deviations.png", "convergence.png",
    "fsm.png", "cma.png", "stick_figure.gif", "compare.png", "compare.html",
)


@dataclass
class ReportResult:
    """What a report wrote: ``files`` (name -> path), the evaluation and the notes."""

    out: Path
    eval_id: int | None
    files: dict[str, Path] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    gif_frames: int = 0


def _check_out(out: Path, names: Sequence[str], force: bool) -> None:
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file, not a folder; name a folder for the report")
    if out.is_dir() and not force:
        clash = [n for n in names if (out / n).exists()]
        if clash:
            raise InputError(
                f"{out} already holds a report ({', '.join(clash[:3])}"
                f"{' ...' if len(clash) > 3 else ''}); pass --force to overwrite it"
            )


class _Steps:
    """A rich progress bar over the report's steps (silent with ``progress=False``)."""

    def __init__(self, progress: bool | None, total: int, what: str) -> None:
        import sys

        self.bar = None
        if progress is None:
            progress = sys.stderr.isatty()
        if progress:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                                transient=False)
            self.bar.start()
            self.task = self.bar.add_task(what, total=total)

    def step(self, what: str) -> None:
        if self.bar is not None:
            self.bar.update(self.task, advance=1, description=what)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _save(fig: Any, path: Path, files: dict[str, Path]) -> None:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=90)
    plt.close(fig)
    files[path.name] = path


def _fmt(v: np.ndarray) -> str:
    return "[" + ", ".join("nan" if not np.isfinite(x) else f"{x:.4g}" for x in v) + "]"


def build_report(study: str | Path, out: str | Path, *, eval_id: int | None = None,
                 force: bool = False, progress: bool | None = None,
                 instants: int = 51) -> ReportResult:
    """Write the report of ``study`` (an HDF5 study file) into the folder ``out``.

    ``eval_id``: the evaluation whose curves are drawn (default: the search
    evaluation with the smallest total deviation).  ``instants``: frames of
    the stick-figure GIF (sampled evenly over the cycle).  Refuses (an
    :class:`InputError`, nothing written) an unknown or failed evaluation, an
    ``out`` that is a file, and an ``out`` that already holds a report unless
    ``force``.
    """
    from paretogait.analysis import (
        best_eval_id,
        fit_statistics,
        gait_figures,
        open_context,
        quantity_curves,
    )
    from paretogait.pareto import non_dominated
    from paretogait.report import animation, figures
    from paretogait.report import html as H
    from paretogait.storage import StudyStore, open_study

    out = Path(out)
    _check_out(out, REPORT_FILES, force)
    stored = open_study(study)
    ctx = open_context(stored)
    cols = stored.columns
    notes: list[str] = []
    if ctx.reference is None:
        notes.append(f"No experimental reference: {ctx.reference_note}; the experimental bands "
                     f"are left out.")
    elif ctx.reference_note:
        notes.append(ctx.reference_note)
    if eval_id is None:
        eval_id = best_eval_id(stored)
        if eval_id is None:
            raise InputError(f"{study}: no COMPLETE evaluation to report")
        chosen = "best evaluation (smallest total deviation)" if stored.metric_labels else \
            "first complete evaluation (the study has no deviations)"
    else:
        chosen = "evaluation chosen with --eval"
    traj = ctx.trajectory(int(eval_id))  # raises for unknown / failed / no curves
    row = ctx.row(int(eval_id))
    out.mkdir(parents=True, exist_ok=True)
    result = ReportResult(out=out, eval_id=int(eval_id), notes=notes)
    files = result.files
    steps = _Steps(progress, 9, f"report of {Path(study).name}")
    sections: list[tuple[str, str]] = []
    try:
        curves = quantity_curves(ctx, int(eval_id))
        stats = fit_statistics(curves)
        gait = gait_figures(ctx, int(eval_id))
        steps.step("curves")
        # --- curves against the reference
        groups = [("kinematics.png", figures.ANGLES, "joint angles"),
                  ("grf.png", figures.FORCES, "ground reaction forces"),
                  ("moments.png", figures.MOMENTS, "joint moments")]
        known = {q for _, names, _ in groups for q in names}
        other = tuple(q for q in curves if q not in known)
        if other:
            groups.append(("curves.png", other, "reference quantities"))
        figs_html = []
        for name, qs, title in groups:
            if any(q in curves for q in qs):
                _save(figures.curve_figure(curves, qs, f"{title}, evaluation {eval_id}"),
                      out / name, files)
                figs_html.append(H.image(out / name, title))
        sections.append((f"Predicted gait against the experiment (evaluation {eval_id})",
                         "\n".join(figs_html)))
        steps.step("activations")
        # --- activations against EMG
        act_html = ""
        if "a" in traj.cycle:
            labels = traj.labels.get("a", ())
            acts = {lab: traj.cycle["a"][i] for i, lab in enumerate(labels) if lab.endswith("_r")}
            emg: dict[str, tuple[str, np.ndarray]] = {}
            mapping = []
            for lab in acts:
                channel = figures.EMG_MAP.get(lab[:-2])
                if channel and ctx.reference is not None and channel in ctx.reference:
                    emg[lab] = (channel, np.asarray(
                        ctx.reference.get(channel).resample(traj.percent).mean))
                mapping.append((lab, channel if lab in emg else "(no EMG channel)"))
            if acts:
                _save(figures.activation_figure(np.asarray(traj.percent), acts, emg),
                      out / "activations.png", files)
                act_html = H.image(out / "activations.png", "activations") + H.table(
                    ["muscle", "EMG channel (envelope scaled to the activation's peak)"], mapping)
                if not emg:
                    act_html += '<p class="note">The reference has no EMG for these muscles.</p>'
                sections.append(("Muscle activations", act_html))
        steps.step("Pareto front")
        # --- Pareto fronts
        search = stored.rows("search")
        ok = search[cols["state"][search] == "COMPLETE"]
        if ok.size >= 2 and len(stored.objective_names) >= 2:
            Fn = cols["F_norm"][ok]
            front = np.isin(cols["eval_id"][ok], stored.pareto_objective)
            _save(figures.scatter_matrix(Fn, stored.objective_names, front,
                                         "normalised objectives J~ (non-dominated in red)"),
                  out / "pareto_objectives.png", files)
            nd_rows = [(int(cols["eval_id"][i]), _fmt(cols["w"][i]), _fmt(cols["F_norm"][i]),
                        _fmt(cols["deviations"][i])) for i in ok[front]]
            sections.append(("Pareto front (objectives)", H.image(
                out / "pareto_objectives.png", "Pareto front") + H.table(
                ["eval_id", "weights w", "J~", "deviations"], nd_rows)))
        if ok.size >= 2 and len(stored.metric_labels) >= 2:
            D = cols["deviations"][ok]
            finite = np.isfinite(D).all(axis=1)
            front = np.zeros(ok.size, dtype=bool)
            if finite.any():
                front[np.flatnonzero(finite)[non_dominated(D[finite])]] = True
            _save(figures.scatter_matrix(D, stored.metric_labels, front,
                                         "deviations (non-dominated in red)"),
                  out / "pareto_deviations.png", files)
            sections.append(("Pareto front (deviations)",
                             H.image(out / "pareto_deviations.png", "deviation front")))
        steps.step("convergence")
        # --- convergence
        if search.size and stored.metric_labels:
            dev = cols["deviations"][search].sum(axis=1)
            _save(figures.convergence_figure(np.arange(search.size), dev, cols["w"][search],
                                             stored.objective_names),
                  out / "convergence.png", files)
            sections.append(("Upper-level convergence", H.image(out / "convergence.png",
                                                                 "convergence")))
        steps.step("reflex controller")
        # --- reflex controller and CMA-ES (where the solver stored them)
        with StudyStore.open(study, "r") as store:
            sol = store.read_solution(int(eval_id))
        if {"fsm_time", "fsm_state_r", "fsm_state_l"} <= set(sol):
            from paretogait_plugins.solvers.reflex.controller import STATES

            _save(figures.fsm_figure(sol["fsm_time"], {"right": sol["fsm_state_r"],
                                                        "left": sol["fsm_state_l"]}, STATES),
                  out / "fsm.png", files)
            sections.append(("Reflex controller state machine", H.image(out / "fsm.png", "fsm")))
        if "cma_best_fitness" in sol and sol["cma_best_fitness"].size:
            gen = np.arange(1, sol["cma_best_fitness"].size + 1)
            series = {"best so far": sol["cma_best_fitness"]}
            for key, label in (("cma_generation_best", "generation best"),
                               ("cma_median", "generation median")):
                if key in sol:
                    series[label] = sol[key]
            _save(figures.cma_figure(gen, series), out / "cma.png", files)
            sections.append(("CMA-ES fitness", H.image(out / "cma.png", "cma")))
        steps.step("stick figure")
        # --- stick figure
        why = animation.can_animate(ctx.model, traj)
        if why:
            notes.append(why)
        else:
            gif = out / "stick_figure.gif"
            result.gif_frames = animation.write_gif(ctx.model, traj, gif, instants=instants)
            files[gif.name] = gif
            sections.insert(0, ("Stick figure over one gait cycle", H.image(gif, "stick figure")))
        steps.step("summary")
        # --- summary table
        info = ctx.info.get(int(eval_id), {})
        summary: dict[str, Any] = {
            "study": str(study), "eval_id": int(eval_id), "chosen": chosen,
            "state": str(cols["state"][row]), "status": str(cols["status"][row]),
            "iterations": int(cols["iterations"][row]),
            "wall_time_s": float(cols["wall_time"][row]),
            "weights": dict(zip(stored.objective_names, map(float, cols["w"][row]))),
            "J": dict(zip(stored.objective_names, map(float, cols["F"][row]))),
            "J_norm": dict(zip(stored.objective_names, map(float, cols["F_norm"][row]))),
            "deviations": dict(zip(stored.metric_labels, map(float, cols["deviations"][row]))),
            "fit": stats, "gait": gait, "info": info,
        }
        rows = [("evaluation", int(eval_id)), ("chosen as", chosen),
                ("state / solver status", f"{summary['state']} / {summary['status']}"),
                ("iterations", summary["iterations"]), ("solve time [s]", summary["wall_time_s"])]
        rows += [(f"w {n}", v) for n, v in summary["weights"].items()]
        rows += [(f"J {n}", v) for n, v in summary["J"].items()]
        rows += [(f"J~ {n}", v) for n, v in summary["J_norm"].items()]
        rows += [(f"deviation {n}", v) for n, v in summary["deviations"].items()]
        if summary["deviations"]:
            rows.append(("deviation (sum)", float(sum(summary["deviations"].values()))))
        rows += [("speed [m/s]", gait["speed"]), ("stride length [m]", gait["stride_length"]),
                 ("stride frequency [1/s]", gait["stride_frequency"]),
                 ("stance [% of cycle]", gait["stance_percent"])]
        fit_rows = [(q, curves[q].unit, s["r2"], s["rmse"]) for q, s in stats.items()]
        table_html = H.table(["", "value"], rows)
        if fit_rows:
            table_html += H.table(["quantity", "unit", "R^2", "RMSE"], fit_rows)
        sections.insert(0, ("Summary", table_html))
        (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float),
                                          encoding="utf-8")
        files["summary.json"] = out / "summary.json"
        steps.step("HTML")
        title = f"paretogait report: {stored.attrs['study_name']} ({Path(study).name})"
        notes.insert(0, f"{stored.n} evaluations in the study; figures of evaluation {eval_id} "
                        f"({chosen}).")
        (out / "report.html").write_text(H.page(title, sections, notes), encoding="utf-8")
        files["report.html"] = out / "report.html"
        steps.step("done")
    finally:
        steps.close()
    return result


def compare_report(studies: Sequence[str | Path], out: str | Path, *, force: bool = False,
                   labels: Sequence[str] | None = None,
                   progress: Callable[[str], None] | None = None) -> ReportResult:
    """The best predictions of several studies on one set of axes (``compare.png``, ``compare.html``)."""
    from paretogait.analysis import best_eval_id, open_context, quantity_curves
    from paretogait.report import figures
    from paretogait.report import html as H
    from paretogait.storage import open_study

    out = Path(out)
    if len(studies) < 2:
        raise InputError("compare needs at least two study files")
    _check_out(out, ("compare.png", "compare.html"), force)
    runs = []
    notes = []
    for k, path in enumerate(studies):
        stored = open_study(path)
        ctx = open_context(stored)
        e = best_eval_id(stored)
        if e is None:
            raise InputError(f"{path}: no COMPLETE evaluation to compare")
        label = labels[k] if labels else f"{Path(path).stem} (eval {e})"
        runs.append((label, quantity_curves(ctx, e)))
        if ctx.reference is None:
            notes.append(f"{path}: {ctx.reference_note}")
        if progress is not None:
            progress(str(path))
    names = [q for group in (figures.ANGLES, figures.FORCES, figures.MOMENTS) for q in group]
    names += [q for _, c in runs for q in c if q not in names]
    out.mkdir(parents=True, exist_ok=True)
    result = ReportResult(out=out, eval_id=None, notes=notes)
    _save(figures.compare_figure(runs, names, "best predictions compared"), out / "compare.png",
          result.files)
    page = H.page("paretogait: best predictions compared",
                  [("Curves", H.image(out / "compare.png", "comparison"))],
                  [f"{label}" for label, _ in runs] + notes)
    (out / "compare.html").write_text(page, encoding="utf-8")
    result.files["compare.html"] = out / "compare.html"
    return result
