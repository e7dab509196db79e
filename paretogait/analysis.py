"""Analysing a stored study: data frames, full-cycle curves against the reference, gait figures.

The functions here read a study file (through :class:`~paretogait.storage.StudyStore`)
and rebuild what is needed to interpret it: the model (from the plugin
record stored in the file) and the reference data (from the stored study
text's ``[reference] path``).  :class:`~paretogait.storage.StoredStudy`'s
``to_dataframe()`` and ``cycles()`` are thin wrappers around
:func:`to_dataframe` and :func:`cycles`.

Curves are compared in the **reference's** units (deg, BW, N*m/kg...): a
model signal is mapped back through the model's
:class:`~paretogait.interfaces.ReferenceMap` (``reference = (model -
offset) / scale``, then converted from the map's unit to the reference's).

pandas and xarray are optional (``pip install -e ".[analysis]"``); the
report needs neither.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from paretogait.errors import InputError, ParetogaitError
from paretogait.reference import _CONVERSIONS, KNOWN_QUANTITIES, _canonical_unit, known_unit

__all__ = [
    "QuantityCurve",
    "StudyContext",
    "cycles",
    "fit_statistics",
    "gait_figures",
    "open_context",
    "quantity_curves",
    "to_dataframe",
]


@dataclass
class QuantityCurve:
    """One reference quantity of an evaluation over the full cycle, in the reference's unit."""

    quantity: str
    unit: str
    percent: np.ndarray
    predicted: np.ndarray
    mean: np.ndarray | None = None
    sd: np.ndarray | None = None


@dataclass
class StudyContext:
    """A stored study with its model and reference data rebuilt (where possible)."""

    stored: Any
    model: Any
    reference: Any = None
    #: Why ``reference`` is ``None`` (or what is odd about it); ``""`` when all is well.
    reference_note: str = ""
    info: dict[int, dict[str, float]] = field(default_factory=dict)
    _trajectories: dict[int, Any] = field(default_factory=dict)

    @property
    def path(self) -> Path:
        return Path(self.stored.path)

    def row(self, eval_id: int) -> int:
        """The table row of ``eval_id``; an :class:`InputError` naming the ids when absent."""
        ids = self.stored.columns["eval_id"]
        rows = np.flatnonzero(ids == int(eval_id))
        if not rows.size:
            shown = ", ".join(str(int(i)) for i in sorted(ids)[:20])
            more = " ..." if len(ids) > 20 else ""
            raise InputError(
                f"{self.path}: no evaluation {eval_id}; its evaluations are {shown or '(none)'}{more}"
            )
        return int(rows[-1])

    def trajectory(self, eval_id: int) -> Any:
        """The stored trajectory of a COMPLETE evaluation (an :class:`InputError` otherwise)."""
        i = self.row(eval_id)
        cols = self.stored.columns
        if cols["state"][i] != "COMPLETE":
            why = str(cols["message"][i] or cols["status"][i])
            raise InputError(
                f"{self.path}: evaluation {eval_id} failed ({why[:120]}): it has no curves; "
                f"pick a COMPLETE evaluation with --eval"
            )
        if eval_id not in self._trajectories:
            from paretogait.storage import StudyStore

            with StudyStore.open(self.path, "r") as store:
                self._trajectories[eval_id] = store.read_trajectory(int(eval_id))
        traj = self._trajectories[eval_id]
        if traj is None or traj.percent is None:
            raise InputError(
                f"{self.path}: evaluation {eval_id} has no stored full-cycle curves "
                f"(run the study with [storage] trajectories = true)"
            )
        return traj


def _model_from_record(plugins: list[dict[str, Any]]) -> Any:
    from paretogait import registry

    for rec in plugins:
        if rec.get("family") == "models":
            return registry.create("models", rec["name"], rec.get("params") or {}, where="model")
    raise InputError("the study file records no model plugin")


def open_context(stored: Any) -> StudyContext:
    """Rebuild the model and load the reference data of a stored study."""
    from paretogait.storage import StudyStore

    if stored.path is None:
        raise InputError("this StoredStudy was not read from a file (use paretogait.open_study)")
    plugins = json.loads(stored.attrs["plugins"])
    model = _model_from_record(plugins)
    with StudyStore.open(stored.path, "r") as store:
        info = store.read_info_table()
    ctx = StudyContext(stored=stored, model=model, info=info)
    ctx.reference, ctx.reference_note = _load_stored_reference(stored, model)
    return ctx


def _load_stored_reference(stored: Any, model: Any) -> tuple[Any, str]:
    """The study's reference data, or ``(None, why not)``."""
    from paretogait.config import expand_path, parse_study
    from paretogait.reference import load_reference

    try:
        spec = parse_study(str(stored.attrs["study_text"]), base_dir=Path(stored.path).parent)
    except ParetogaitError as exc:
        return None, f"the stored study text does not parse ({exc})"
    if spec.reference is None:
        return None, "the study has no [reference] section: no experimental curves"
    path = expand_path(spec.reference.path, Path(stored.path).parent)
    if not path.is_file():
        alt = expand_path(spec.reference.path, Path.cwd())
        if not alt.is_file():
            return None, f"reference file {spec.reference.path} not found ({path})"
        path = alt
    note = ""
    want = str(stored.attrs.get("reference_sha256", ""))
    if want and hashlib.sha256(path.read_bytes()).hexdigest() != want:
        note = f"note: {path} differs from the reference file the study was run with"
    extra = {q: m.unit for q, m in model.reference_maps().items()}
    try:
        ref = load_reference(path, extra_units=extra)
    except ParetogaitError as exc:
        return None, f"reference file {path} cannot be read ({exc})"
    return ref, note


def _to_reference_units(value: np.ndarray, rmap: Any, ref_unit: str) -> np.ndarray:
    """A model signal in the reference quantity's unit (the inverse of ``model_curves``)."""
    v = (np.asarray(value, dtype=float) - rmap.offset) / rmap.scale
    src = _canonical_unit(rmap.unit)
    if src == ref_unit:
        return v
    return v * _CONVERSIONS[(src, ref_unit)]


def quantity_curves(ctx: StudyContext, eval_id: int) -> dict[str, QuantityCurve]:
    """Every quantity the model maps, predicted over the full cycle, with the reference's mean/SD."""
    traj = ctx.trajectory(eval_id)
    percent = np.asarray(traj.percent, dtype=float)
    ref = ctx.reference
    out: dict[str, QuantityCurve] = {}
    for q, rmap in ctx.model.reference_maps().items():
        if rmap.signal not in traj.cycle:
            continue
        labels = traj.labels.get(rmap.signal, ())
        if rmap.channel not in labels:
            continue
        raw = traj.cycle[rmap.signal][labels.index(rmap.channel)]
        unit = known_unit(q) or _canonical_unit(rmap.unit)
        if ref is not None and q in ref:
            unit = ref.get(q).unit
        if unit != _canonical_unit(rmap.unit) and (_canonical_unit(rmap.unit), unit) not in _CONVERSIONS:
            unit = _canonical_unit(rmap.unit)
        pred = _to_reference_units(raw, rmap, unit)
        mean = sd = None
        if ref is not None and q in ref:
            curve = ref.get(q).resample(percent)
            mean = np.asarray(curve.mean)
            sd = None if curve.sd is None else np.asarray(curve.sd)
        out[q] = QuantityCurve(q, unit, percent, pred, mean, sd)
    return out


def fit_statistics(curves: dict[str, QuantityCurve]) -> dict[str, dict[str, float]]:
    """Per quantity with reference data: ``r2`` (coefficient of determination) and ``rmse``."""
    out: dict[str, dict[str, float]] = {}
    for q, c in curves.items():
        if c.mean is None:
            continue
        res = c.predicted - c.mean
        ss_res = float(np.sum(res**2))
        ss_tot = float(np.sum((c.mean - c.mean.mean()) ** 2))
        r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")
        out[q] = {"r2": r2, "rmse": float(np.sqrt(np.mean(res**2)))}
    return out


def _rising(t: np.ndarray, f: np.ndarray, threshold: float) -> np.ndarray:
    on = f > threshold
    i = np.flatnonzero(~on[:-1] & on[1:])
    return t[i + 1]


def gait_figures(ctx: StudyContext, eval_id: int, *, threshold: float = 20.0) -> dict[str, float]:
    """Speed (m/s), stride time (s), stride length (m), stride frequency (1/s), stance share (%).

    The vertical GRF channel is the model's map of ``grf_vertical`` (in
    body weights here; ``threshold`` in N is divided by the body weight).
    Stride time: the mean interval between right heel strikes over the
    stored time grid when it holds two or more, else twice the simulated
    interval (a symmetric half cycle, as collocation solves).
    """
    traj = ctx.trajectory(eval_id)
    t = np.asarray(traj.time, dtype=float)
    duration = float(t[-1] - t[0]) if t.size > 1 else float("nan")
    speed = traj.distance / duration if duration > 0 else float("nan")
    out = {"speed": speed, "stride_time": float("nan"), "stride_length": float("nan"),
           "stride_frequency": float("nan"), "stance_percent": float("nan")}
    rmap = ctx.model.reference_maps().get("grf_vertical")
    if rmap is None or rmap.signal not in traj.signals:
        return out
    labels = traj.labels.get(rmap.signal, ())
    if rmap.channel not in labels:
        return out
    k = labels.index(rmap.channel)
    f_time = np.asarray(traj.signals[rmap.signal][k], dtype=float)
    strikes = _rising(t, f_time, threshold)
    stride = float(np.mean(np.diff(strikes))) if strikes.size >= 2 else 2.0 * duration
    out["stride_time"] = stride
    out["stride_length"] = speed * stride
    out["stride_frequency"] = 1.0 / stride if stride > 0 else float("nan")
    if rmap.signal in traj.cycle:
        f_cycle = np.asarray(traj.cycle[rmap.signal][k], dtype=float)
        p = np.asarray(traj.percent, dtype=float)
        on = (f_cycle > threshold).astype(float)
        out["stance_percent"] = float(np.trapezoid(on, p) / (p[-1] - p[0]) * 100.0)
    return out


def best_eval_id(stored: Any) -> int | None:
    """The evaluation a report or an export shows by default: :meth:`StoredStudy.best`
    (the project's one rule for "best"); for a study without deviations, the first
    COMPLETE search evaluation (else the first COMPLETE one)."""
    best = stored.best()
    if best is not None:
        return best.eval_id
    cols = stored.columns
    ok = np.flatnonzero((cols["state"] == "COMPLETE") & (cols["role"] == "search"))
    if not ok.size:
        ok = np.flatnonzero(cols["state"] == "COMPLETE")
    return int(cols["eval_id"][ok[0]]) if ok.size else None


def _need(module: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError(
            f"{module} is needed for this (pip install -e \".[analysis]\")"
        ) from None


def to_dataframe(stored: Any, *, fit: bool = False) -> Any:
    """One row per evaluation, as Optuna's ``trials_dataframe()``.

    Columns: ``eval_id, role, state``, ``w_<objective>``, ``F_<objective>``,
    ``Fnorm_<objective>``, ``dev_<label>``, ``deviation`` (their sum),
    ``status, message, iterations, wall_time, worker, seed, distance,
    timestamp``, ``info_<key>`` (the solver's figures) and, with
    ``fit=True`` (reads every trajectory), ``r2_<quantity>`` and
    ``rmse_<quantity>`` against the reference data.
    """
    pd = _need("pandas")
    cols = stored.columns
    data: dict[str, Any] = {
        "eval_id": cols["eval_id"].astype(int),
        "role": cols["role"].astype(str),
        "state": cols["state"].astype(str),
    }
    for j, name in enumerate(stored.objective_names):
        data[f"w_{name}"] = cols["w"][:, j]
    for j, name in enumerate(stored.objective_names):
        data[f"F_{name}"] = cols["F"][:, j]
    for j, name in enumerate(stored.objective_names):
        data[f"Fnorm_{name}"] = cols["F_norm"][:, j]
    for j, label in enumerate(stored.metric_labels):
        data[f"dev_{label}"] = cols["deviations"][:, j]
    if stored.metric_labels:
        data["deviation"] = cols["deviations"].sum(axis=1)
    for name in ("status", "message", "worker"):
        data[name] = cols[name].astype(str)
    for name in ("iterations", "seed"):
        data[name] = cols[name].astype(int)
    for name in ("wall_time", "distance", "timestamp"):
        data[name] = cols[name].astype(float)
    frame = pd.DataFrame(data)
    ctx = None
    if stored.path is not None:
        from paretogait.storage import StudyStore

        with StudyStore.open(stored.path, "r") as store:
            info = store.read_info_table()
        keys = sorted({k for v in info.values() for k in v})
        for k in keys:
            frame[f"info_{k}"] = [info.get(int(e), {}).get(k, math.nan) for e in data["eval_id"]]
        if fit:
            ctx = open_context(stored)
    if fit:
        if ctx is None:
            raise InputError("fit=True needs a StoredStudy read from a file")
        rows: list[dict[str, float]] = []
        for i, e in enumerate(data["eval_id"]):
            stats: dict[str, float] = {}
            if data["state"][i] == "COMPLETE":
                try:
                    for q, s in fit_statistics(quantity_curves(ctx, int(e))).items():
                        stats[f"r2_{q}"], stats[f"rmse_{q}"] = s["r2"], s["rmse"]
                except InputError:
                    pass
            rows.append(stats)
        extra = pd.DataFrame(rows, index=frame.index)
        frame = pd.concat([frame, extra], axis=1)
    return frame


def cycles(stored: Any, eval_id: int, *, tidy: bool = False) -> Any:
    """The full-cycle curves of one evaluation.

    By default an ``xarray.Dataset`` with coordinates ``quantity`` and
    ``percent`` and variables ``predicted``, ``mean`` and ``sd`` (the
    reference's, NaN where it has none), ``unit`` per quantity, in the
    reference's units; with ``tidy=True`` a ``pandas.DataFrame`` with
    columns ``quantity, unit, percent_gait_cycle, predicted, mean, sd``
    (the tidy reference format plus ``predicted``).
    """
    ctx = open_context(stored)
    curves = quantity_curves(ctx, int(eval_id))
    if not curves:
        raise InputError(f"{stored.path}: the model maps no reference quantity to a stored signal")
    percent = next(iter(curves.values())).percent
    names = list(curves)
    nan = np.full(percent.size, np.nan)
    pred = np.array([curves[q].predicted for q in names])
    mean = np.array([curves[q].mean if curves[q].mean is not None else nan for q in names])
    sd = np.array([curves[q].sd if curves[q].sd is not None else nan for q in names])
    units = [curves[q].unit for q in names]
    if tidy:
        pd = _need("pandas")
        return pd.DataFrame({
            "quantity": np.repeat(names, percent.size),
            "unit": np.repeat(units, percent.size),
            "percent_gait_cycle": np.tile(percent, len(names)),
            "predicted": pred.ravel(),
            "mean": mean.ravel(),
            "sd": sd.ravel(),
        })
    xr = _need("xarray")
    return xr.Dataset(
        {
            "predicted": (("quantity", "percent"), pred),
            "mean": (("quantity", "percent"), mean),
            "sd": (("quantity", "percent"), sd),
            "unit": (("quantity",), np.array(units, dtype=object)),
        },
        coords={"quantity": names, "percent": percent},
        attrs={"study": str(stored.path), "eval_id": int(eval_id),
               "reference": ctx.reference_note or (str(ctx.reference.source)
                                                   if ctx.reference is not None else "")},
    )


#: Units of the known quantities, re-exported for the report's axis labels.
UNITS = dict(KNOWN_QUANTITIES)
