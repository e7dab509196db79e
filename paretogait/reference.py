"""Reference data: mean and SD per percent of gait cycle, for named quantities.

A :class:`Reference` holds one :class:`ReferenceCurve` per quantity (joint
angle, ground reaction force, joint moment, power, EMG envelope), each on its
own percent-of-cycle grid.  :func:`load_reference` reads the tidy CSV format
of ``../shared/data`` (see its ``PROVENANCE.md``) and OpenSim ``.sto``/``.mot``
files; :func:`model_curves` maps the curves onto a model's signals through
the model's :class:`~paretogait.interfaces.ReferenceMap`.

Quantities, units and sign conventions
--------------------------------------
All curves are for the **right leg** unless the name ends in ``_l`` (left
leg, same unit and convention).  0 % is right heel strike; the cycle is
periodic, so 0 % and 100 % are the same instant.  Signs follow OpenSim's
coordinate conventions, as in the sources (nothing is flipped on loading):

=============================  =========  ==========================================
quantity                       unit       positive means
=============================  =========  ==========================================
``hip_flexion``                deg        hip flexion
``knee_angle``                 deg        knee **extension**; flexion is negative
``ankle_angle``                deg        dorsiflexion; plantarflexion is negative
``pelvis_tilt``                deg        posterior tilt (rotation about global +z)
``lumbar_extension``           deg        trunk extension relative to the pelvis
other OpenSim coordinates      deg        OpenSim's own (``hip_adduction``,
                                          ``subtalar_angle``, ``pelvis_list``...)
``pelvis_tx/ty/tz``            m          forward / up / right (translations)
``grf_vertical``               BW         upward force on the foot / (m g)
``grf_ap``                     BW         forward (walking direction); braking < 0
``grf_ml``                     BW         global +z (rightward)
``<joint>_moment``             N*m/kg     internal net moment, same sign as the
                                          coordinate (``knee_moment`` + = extension,
                                          ``ankle_moment`` + = dorsiflexion)
``<joint>_power``              W/kg       moment x angular velocity
``emg_<muscle>``               a.u.       processed envelope, not normalised to MVC
=============================  =========  ==========================================

:data:`KNOWN_QUANTITIES` is that table as data; a name outside it (other than
``emg_<muscle>``) is rejected with a close-match suggestion, and a unit that
disagrees with the known unit of its quantity is an error.

Validation
----------
Every problem with a file raises :class:`~paretogait.errors.ReferenceError_`
with a one-line message that names the file: missing file, empty file,
missing or unexpected columns, non-numeric or NaN values (quantity and line),
negative SD, zero SD with a non-zero mean (quantity and percent), unknown
quantity, unit mismatch, duplicate percent rows, percent outside [0, 100].
An SD of exactly 0 where the mean is exactly 0 is accepted: it is the
structural zero of a ground reaction force in swing (no contact in any
trial), present in the published tidy files.

OpenSim files
-------------
``.sto``/``.mot``: a header up to ``endheader`` (``inDegrees=yes|no``; pass
``in_degrees=`` for files whose header lacks it), a ``time`` column and one
column per coordinate, named ``hip_flexion_r`` or by component path
``/jointset/hip_r/hip_flexion_r/value``.  The time span maps onto 0-100 % of
the cycle (or onto 0-50 % with ``half_cycle=True``, the second half then
completed from the other leg by left/right symmetry).  A ``_r`` suffix is
dropped (right leg = the tidy names), ``_l`` is kept; Moco's 2D ``lumbar``
coordinate is ``lumbar_extension``.  Rotational coordinates in radians
(``inDegrees=no``) are converted to degrees; translations stay in m.
Ground reaction force columns ``ground_force_{r,l}_v{x,y,z}`` (or Hamner's
``{R,L}_ground_force_v{x,y,z}``) in N become ``grf_ap``/``grf_vertical``/
``grf_ml`` in body weights, which needs ``body_mass=`` (kg, with
g = 9.80665 m/s^2); centre-of-pressure and torque columns are skipped.  Such
files carry no SD: ``ReferenceCurve.sd`` is ``None`` and metrics that need it
say so.
"""

from __future__ import annotations

import csv
import difflib
import math
import os
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from paretogait.errors import InputError, ReferenceError_

if TYPE_CHECKING:  # pragma: no cover
    from paretogait.interfaces import Model

__all__ = [
    "GRAVITY",
    "KNOWN_QUANTITIES",
    "TIDY_COLUMNS",
    "ModelCurve",
    "Reference",
    "ReferenceCurve",
    "known_unit",
    "load_reference",
    "model_curves",
]

#: Columns of the tidy CSV format, in order.
TIDY_COLUMNS: tuple[str, ...] = ("quantity", "unit", "percent_gait_cycle", "mean", "sd")

#: Standard gravity, used to turn forces in N into body weights.
GRAVITY = 9.80665

_ROTATIONS = (
    "pelvis_tilt", "pelvis_list", "pelvis_rotation",
    "lumbar_extension", "lumbar_bending", "lumbar_rotation",
)
_SIDED_ROTATIONS = (
    "hip_flexion", "hip_adduction", "hip_rotation",
    "knee_angle", "ankle_angle", "subtalar_angle", "mtp_angle",
)
_TRANSLATIONS = ("pelvis_tx", "pelvis_ty", "pelvis_tz")
_GRFS = ("grf_vertical", "grf_ap", "grf_ml")
_MOMENTS = ("hip_moment", "knee_moment", "ankle_moment", "hip_adduction_moment",
            "subtalar_moment")
_POWERS = ("hip_power", "knee_power", "ankle_power")
_UNSIDED_MOMENTS = ("lumbar_moment",)

#: Quantities that exist for each leg (``name`` = right, ``name_l`` = left).
_SIDED: frozenset[str] = frozenset(_SIDED_ROTATIONS + _GRFS + _MOMENTS + _POWERS)

#: Known reference quantities (right leg and unsided) and their units.
#: Left-leg variants (``<name>_l``) and ``emg_<muscle>`` (a.u.) are known too.
KNOWN_QUANTITIES: dict[str, str] = {
    **{q: "deg" for q in _ROTATIONS + _SIDED_ROTATIONS},
    **{q: "m" for q in _TRANSLATIONS},
    **{q: "BW" for q in _GRFS},
    **{q: "N*m/kg" for q in _MOMENTS + _UNSIDED_MOMENTS},
    **{q: "W/kg" for q in _POWERS},
}

_UNIT_ALIASES: dict[str, str] = {
    "degrees": "deg", "degree": "deg", "°": "deg",
    "N.m/kg": "N*m/kg", "N·m/kg": "N*m/kg", "Nm/kg": "N*m/kg", "N m/kg": "N*m/kg",
    "au": "a.u.", "a.u": "a.u.",
}

_EMG = re.compile(r"^emg_[a-z0-9_]+$")

#: Unit conversions from reference unit to model unit (factor).
_CONVERSIONS: dict[tuple[str, str], float] = {
    ("deg", "rad"): math.pi / 180.0,
    ("rad", "deg"): 180.0 / math.pi,
    ("m", "mm"): 1000.0,
    ("mm", "m"): 1e-3,
}


def known_unit(quantity: str) -> str | None:
    """Unit of a known quantity (``None`` when the name is not known).

    >>> known_unit("knee_angle"), known_unit("grf_vertical_l"), known_unit("emg_soleus")
    ('deg', 'BW', 'a.u.')
    """
    if quantity in KNOWN_QUANTITIES:
        return KNOWN_QUANTITIES[quantity]
    if quantity.endswith("_l") and quantity[:-2] in _SIDED:
        return KNOWN_QUANTITIES[quantity[:-2]]
    if _EMG.match(quantity):
        return "a.u."
    return None


def _unknown_quantity_message(name: str, where: str) -> str:
    candidates = sorted(KNOWN_QUANTITIES) + sorted(f"{q}_l" for q in _SIDED)
    hint = ""
    if name.endswith("_r") and known_unit(name[:-2]) is not None:
        hint = f" (did you mean {name[:-2]!r}? right-leg quantities carry no suffix)"
    else:
        close = difflib.get_close_matches(name, candidates, n=1)
        if close:
            hint = f" (did you mean {close[0]!r}?)"
    return (
        f"{where}: unknown quantity {name!r}{hint}; known: {', '.join(sorted(KNOWN_QUANTITIES))}, "
        f"their left-leg '<name>_l' variants and 'emg_<muscle>'"
    )


def _canonical_unit(unit: str) -> str:
    unit = unit.strip()
    return _UNIT_ALIASES.get(unit, unit)


def _readonly(a: Any) -> np.ndarray:
    arr = np.array(a, dtype=float).ravel()
    arr.flags.writeable = False
    return arr


# ------------------------------------------------------------------ classes
@dataclass(frozen=True, eq=False)
class ReferenceCurve:
    """Mean (and SD) of one quantity on a percent-of-cycle grid.

    ``percent`` is strictly increasing within [0, 100]; ``mean`` and ``sd``
    have its length.  ``sd`` is ``None`` when the source has no SD (OpenSim
    files).  Arrays are read-only copies.
    """

    quantity: str
    unit: str
    percent: np.ndarray
    mean: np.ndarray
    sd: np.ndarray | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "percent", _readonly(self.percent))
        object.__setattr__(self, "mean", _readonly(self.mean))
        if self.sd is not None:
            object.__setattr__(self, "sd", _readonly(self.sd))
        n = self.percent.size
        if self.mean.size != n or (self.sd is not None and self.sd.size != n):
            raise InputError(
                f"reference curve {self.quantity!r}: percent, mean and sd must have the same "
                f"length; got {n}, {self.mean.size}, {None if self.sd is None else self.sd.size}"
            )
        if n < 2 or np.any(np.diff(self.percent) <= 0):
            raise InputError(
                f"reference curve {self.quantity!r}: percent must hold at least 2 strictly "
                f"increasing values"
            )
        if self.percent[0] < 0 or self.percent[-1] > 100:
            raise InputError(f"reference curve {self.quantity!r}: percent must lie in [0, 100]")

    @property
    def has_sd(self) -> bool:
        return self.sd is not None

    def resample(self, percent_grid: Any) -> ReferenceCurve:
        """The curve linearly interpolated onto ``percent_grid`` (values in [0, 100]).

        Periodic: between the last sample and the first of the next cycle
        (e.g. from 99 % to 100 % = 0 %) it interpolates across the wrap, so
        a grid point of 100 % gets the 0 % value when the curve has no 100 %
        sample (and vice versa).  Where the curve has both 0 % and 100 %
        samples they are used as given.  Exact at the curve's own samples.
        """
        grid = _check_grid(percent_grid)
        xp, mp, sp = self._periodic_knots()
        mean = np.interp(grid, xp, mp)
        sd = None if sp is None else np.interp(grid, xp, sp)
        return ReferenceCurve(self.quantity, self.unit, grid, mean, sd)

    def _periodic_knots(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        x, m, s = self.percent, self.mean, self.sd
        has0, has100 = x[0] == 0.0, x[-1] == 100.0
        if has0 and has100:
            return x, m, s
        if has0:
            idx_x = np.append(x, 100.0)
            idx = np.append(np.arange(x.size), 0)
        elif has100:
            idx_x = np.insert(x, 0, 0.0)
            idx = np.insert(np.arange(x.size), 0, x.size - 1)
        else:
            idx_x = np.concatenate([[x[-1] - 100.0], x, [x[0] + 100.0]])
            idx = np.concatenate([[x.size - 1], np.arange(x.size), [0]])
        return idx_x, m[idx], None if s is None else s[idx]

    def to_dict(self) -> dict[str, Any]:
        return {
            "quantity": self.quantity,
            "unit": self.unit,
            "percent": np.array(self.percent),
            "mean": np.array(self.mean),
            "sd": None if self.sd is None else np.array(self.sd),
        }


def _check_grid(percent_grid: Any) -> np.ndarray:
    try:
        grid = np.asarray(percent_grid, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"percent grid must be numbers; got {percent_grid!r}") from None
    if grid.ndim != 1 or grid.size == 0:
        raise InputError(f"percent grid must be a non-empty 1-D array; got shape {grid.shape}")
    if not np.all(np.isfinite(grid)) or grid.min() < 0 or grid.max() > 100:
        raise InputError(
            f"percent grid must be finite and within [0, 100]; got [{grid.min()}, {grid.max()}]"
        )
    return grid


@dataclass(frozen=True, eq=False)
class Reference:
    """Reference data: one :class:`ReferenceCurve` per quantity.

    ``quantities`` keeps the order of the source file and must not be
    mutated; ``source`` is the file it was loaded from (``None`` when built
    in memory), ``speed`` the gait speed in m/s when known.  Plain arrays
    and strings only, so it pickles cheaply; :meth:`to_dict` /
    :meth:`from_dict` give a dict of arrays (for HDF5).
    """

    quantities: dict[str, ReferenceCurve]
    source: Path | None = None
    speed: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "quantities", dict(self.quantities))
        for name, curve in self.quantities.items():
            if name != curve.quantity:
                raise InputError(f"reference key {name!r} != curve quantity {curve.quantity!r}")
        if self.source is not None:
            object.__setattr__(self, "source", Path(self.source))

    # mapping-like access
    def __contains__(self, quantity: object) -> bool:
        return quantity in self.quantities

    def __iter__(self) -> Iterator[str]:
        return iter(self.quantities)

    def __len__(self) -> int:
        return len(self.quantities)

    @property
    def names(self) -> list[str]:
        return list(self.quantities)

    @property
    def has_sd(self) -> bool:
        """True when every curve has an SD."""
        return all(c.has_sd for c in self.quantities.values())

    def _where(self) -> str:
        return f"reference {self.source}" if self.source is not None else "reference"

    def get(self, quantity: str) -> ReferenceCurve:
        """The curve of ``quantity``; else :class:`ReferenceError_` naming the available ones."""
        try:
            return self.quantities[quantity]
        except KeyError:
            close = difflib.get_close_matches(quantity, list(self.quantities), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ReferenceError_(
                f"{self._where()}: no quantity {quantity!r}{hint}; it has: "
                f"{', '.join(self.quantities) or '(none)'}"
            ) from None

    def select(self, quantities: Iterable[str]) -> Reference:
        """A reference with only ``quantities`` (in that order)."""
        names = list(quantities)
        return Reference({q: self.get(q) for q in names}, self.source, self.speed)

    def resample(self, percent_grid: Any) -> Reference:
        """Every curve resampled onto ``percent_grid`` (see :meth:`ReferenceCurve.resample`)."""
        grid = _check_grid(percent_grid)
        return Reference(
            {q: c.resample(grid) for q, c in self.quantities.items()}, self.source, self.speed
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain data: ``{"source", "speed", "quantities": {name: curve dict}}``."""
        return {
            "source": None if self.source is None else str(self.source),
            "speed": self.speed,
            "quantities": {q: c.to_dict() for q, c in self.quantities.items()},
        }

    @staticmethod
    def from_dict(data: Mapping[str, Any]) -> Reference:
        """Inverse of :meth:`to_dict`."""
        curves = {
            q: ReferenceCurve(q, d["unit"], d["percent"], d["mean"], d.get("sd"))
            for q, d in data["quantities"].items()
        }
        src = data.get("source")
        return Reference(curves, None if src is None else Path(src), data.get("speed"))


# ----------------------------------------------------------------- loading
def load_reference(
    path: str | Path,
    *,
    speed: float | None = None,
    quantities: Sequence[str] | None = None,
    body_mass: float | None = None,
    in_degrees: bool | None = None,
    half_cycle: bool = False,
    extra_units: Mapping[str, str] | None = None,
) -> Reference:
    """Load reference data from a tidy CSV or an OpenSim ``.sto``/``.mot`` file.

    Parameters
    ----------
    path:
        ``*.csv`` (tidy format: ``quantity, unit, percent_gait_cycle, mean,
        sd``) or ``*.sto``/``*.mot``.
    speed:
        Gait speed of the data in m/s, stored as ``Reference.speed``.  When
        omitted it is read from a file name ending in ``_<n>ms`` (e.g.
        ``tidy_hamner2013_3ms.csv``) or, for OpenSim files with
        ``pelvis_tx``, computed as distance over time; else ``None``.
    quantities:
        Keep only these quantities (in this order); a name not in the file
        is an error.  Rows or columns not selected are ignored
        without being checked.
    body_mass:
        Body mass in kg, needed to turn OpenSim GRF columns (N) into body weights.
    in_degrees:
        For OpenSim files whose header has no ``inDegrees`` line.
    half_cycle:
        OpenSim files only: the file holds half a symmetric cycle (as
        Moco's predictive examples do); it maps onto 0-50 % and the
        other half is built from the opposite leg.
    extra_units:
        Quantities beyond the known table, with their units (the study
        runner passes the quantities its model maps, e.g. a test model's).

    Raises
    ------
    ReferenceError_
        With a one-line message naming the file and the problem.

    Examples
    --------
    >>> from paretogait.paths import shared_data_dir
    >>> ref = load_reference(shared_data_dir() / "falisse2019" / "tidy_falisse2019.csv",
    ...                      quantities=["knee_angle", "grf_vertical"])
    >>> knee = ref.get("knee_angle")
    >>> knee.unit, knee.percent[:3].tolist(), bool(knee.mean.min() < -60)
    ('deg', [0.0, 1.0, 2.0], True)
    >>> ref.resample([0, 50, 100]).get("grf_vertical").mean.shape
    (3,)
    """
    path = Path(path)
    if not path.is_file():
        raise ReferenceError_(f"reference file not found: {path}")
    try:
        size = path.stat().st_size
        if not os.access(path, os.R_OK):
            raise PermissionError(13, "permission denied")
    except OSError as exc:
        raise ReferenceError_(f"reference {path} cannot be read: {exc.strerror or exc}") from None
    if size > MAX_REFERENCE_BYTES:
        raise ReferenceError_(
            f"reference {path}: {size} bytes is larger than a reference file may be (at most "
            f"{MAX_REFERENCE_BYTES})"
        )
    if speed is not None and not (isinstance(speed, (int, float)) and math.isfinite(speed)
                                  and speed > 0):
        raise ReferenceError_(f"reference {path}: speed must be a number > 0 (m/s); got {speed!r}")
    if quantities is not None:
        if isinstance(quantities, str) or not all(isinstance(q, str) for q in quantities):
            raise ReferenceError_(
                f"reference {path}: quantities must be a list of names; got {quantities!r}"
            )
        if not quantities:
            raise ReferenceError_(f"reference {path}: quantities must name at least one quantity")
        if len(set(quantities)) != len(quantities):
            raise ReferenceError_(f"reference {path}: quantities lists a name twice: {quantities}")
    ext = path.suffix.lower()
    if ext == ".csv":
        if half_cycle or body_mass is not None or in_degrees is not None:
            raise ReferenceError_(
                f"reference {path}: half_cycle, body_mass and in_degrees apply to OpenSim "
                f"files only"
            )
        curves, available = _load_tidy_csv(path, quantities, extra_units or {})
        inferred = None
    elif ext in (".sto", ".mot"):
        curves, available, inferred = _load_opensim(
            path, quantities, body_mass, in_degrees, half_cycle
        )
    else:
        raise ReferenceError_(
            f"reference {path}: unsupported file type {ext or '(none)'!r}; use .csv (tidy), "
            f".sto or .mot"
        )
    if quantities is not None:
        missing = [q for q in quantities if q not in curves]
        if missing:
            raise ReferenceError_(
                f"reference {path}: quantities not in the file: {', '.join(missing)}; it has: "
                f"{', '.join(available)}"
            )
        curves = {q: curves[q] for q in quantities}
    if speed is None:
        m = re.search(r"_(\d+(?:[.p]\d+)?)ms$", path.stem)
        speed = float(m.group(1).replace("p", ".")) if m else inferred
    return Reference(curves, path, None if speed is None else float(speed))


#: Largest reference file read (bytes), and longest field of a tidy CSV (characters).
MAX_REFERENCE_BYTES = 64 * 1024 * 1024
MAX_FIELD_CHARS = 1000


def _load_tidy_csv(
    path: Path, quantities: Sequence[str] | None, extra_units: Mapping[str, str]
) -> tuple[dict[str, ReferenceCurve], list[str]]:
    try:
        return _read_tidy_csv(path, quantities, extra_units)
    except UnicodeDecodeError as exc:
        raise ReferenceError_(
            f"reference {path}: not UTF-8 text (byte {exc.start} cannot be decoded)"
        ) from None
    except csv.Error as exc:
        raise ReferenceError_(f"reference {path}: not a readable CSV file ({exc})") from None


def _read_tidy_csv(
    path: Path, quantities: Sequence[str] | None, extra_units: Mapping[str, str]
) -> tuple[dict[str, ReferenceCurve], list[str]]:
    with path.open(newline="", encoding="utf-8-sig") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        while header is not None and not any(h.strip() for h in header):
            header = next(reader, None)
        if header is None:
            raise ReferenceError_(f"reference {path}: empty file")
        header = [h.strip() for h in header]
        missing = [c for c in TIDY_COLUMNS if c not in header]
        if missing:
            raise ReferenceError_(
                f"reference {path}: missing columns {', '.join(missing)}; expected exactly "
                f"{', '.join(TIDY_COLUMNS)}"
            )
        extra = [c for c in header if c not in TIDY_COLUMNS]
        if extra or len(header) != len(TIDY_COLUMNS):
            raise ReferenceError_(
                f"reference {path}: unexpected columns {', '.join(extra) or '(repeated names)'}; "
                f"expected exactly {', '.join(TIDY_COLUMNS)}"
            )
        col = {c: header.index(c) for c in TIDY_COLUMNS}
        rows: dict[str, list[tuple[int, float, float, float]]] = {}
        units: dict[str, str] = {}
        available: dict[str, None] = {}
        for row in reader:
            line = reader.line_num
            if not any(cell.strip() for cell in row):
                continue
            if len(row) != len(header):
                raise ReferenceError_(
                    f"reference {path}: line {line} has {len(row)} fields, expected {len(header)}"
                )
            longest = max(len(cell) for cell in row)
            if longest > MAX_FIELD_CHARS:
                raise ReferenceError_(
                    f"reference {path}: line {line} has a field of {longest} characters (at most "
                    f"{MAX_FIELD_CHARS})"
                )
            q = row[col["quantity"]].strip()
            available[q] = None
            if quantities is not None and q not in quantities:
                continue
            unit = _canonical_unit(row[col["unit"]])
            if q not in units:
                want = known_unit(q) or extra_units.get(q)
                if want is None:
                    where = f"reference {path}, line {line}"
                    raise ReferenceError_(_unknown_quantity_message(q, where))
                if unit != want:
                    raise ReferenceError_(
                        f"reference {path}, line {line}: quantity {q!r} has unit {unit!r}, "
                        f"but its unit is {want!r}"
                    )
                units[q] = unit
                rows[q] = []
            elif unit != units[q]:
                raise ReferenceError_(
                    f"reference {path}, line {line}: quantity {q!r} has unit {unit!r} here and "
                    f"{units[q]!r} above"
                )
            values = []
            for c in ("percent_gait_cycle", "mean", "sd"):
                text = row[col[c]].strip()
                try:
                    v = float(text)
                except ValueError:
                    v = float("nan")
                if not math.isfinite(v):
                    raise ReferenceError_(
                        f"reference {path}, line {line}: quantity {q!r} has a non-numeric or "
                        f"NaN {c} {text!r}"
                    )
                values.append(v)
            rows[q].append((line, *values))
    if not available:
        raise ReferenceError_(f"reference {path}: empty file (no data rows)")
    return {q: _tidy_curve(path, q, units[q], r) for q, r in rows.items()}, list(available)


def _tidy_curve(path: Path, q: str, unit: str,
                rows: list[tuple[int, float, float, float]]) -> ReferenceCurve:
    rows = sorted(rows, key=lambda r: r[1])
    for (la, pa, _, _), (lb, pb, _, _) in pairwise(rows):
        if pa == pb:
            raise ReferenceError_(
                f"reference {path}: quantity {q!r} has duplicate rows at {pa:g} % "
                f"(lines {la} and {lb})"
            )
    for line, p, m, s in rows:
        if not 0.0 <= p <= 100.0:
            raise ReferenceError_(
                f"reference {path}, line {line}: quantity {q!r} has percent_gait_cycle {p:g} "
                f"outside [0, 100]"
            )
        if s < 0 or (s == 0 and m != 0):
            raise ReferenceError_(
                f"reference {path}, line {line}: quantity {q!r} has sd {s:g} at {p:g} %; "
                f"sd must be > 0 (0 only where the mean is 0 too)"
            )
    if len(rows) < 2:
        raise ReferenceError_(f"reference {path}: quantity {q!r} needs at least 2 percent rows")
    arr = np.array([r[1:] for r in rows])
    return ReferenceCurve(q, unit, arr[:, 0], arr[:, 1], arr[:, 2])


_GRF_COLUMN = re.compile(
    r"^(?:ground_force_(?P<s1>[rl])_|(?P<s2>[RL])_ground_force_)(?P<kind>[vp])(?P<axis>[xyz])$"
)
_GRF_AXES = {"x": "grf_ap", "y": "grf_vertical", "z": "grf_ml"}
_COORD_ALIASES = {"lumbar": "lumbar_extension"}


def _opensim_name(column: str) -> tuple[str | None, str]:
    """(quantity name or None to skip, kind) of an OpenSim column; kind is coord/grf/skip/other."""
    name = column
    if "/" in column:
        parts = [p for p in column.split("/") if p]
        if len(parts) >= 2 and parts[-1] == "value":
            name = parts[-2]
        else:
            return column, "other"
    if name.startswith("ground_torque_") or re.match(r"^[RL]_ground_torque_", name):
        return None, "skip"
    m = _GRF_COLUMN.match(name)
    if m:
        if m["kind"] == "p":
            return None, "skip"
        side = (m["s1"] or m["s2"]).lower()
        base = _GRF_AXES[m["axis"]]
        return (base if side == "r" else f"{base}_l"), "grf"
    name = _COORD_ALIASES.get(name, name)
    if name.endswith("_r") and name[:-2] in _SIDED:
        return name[:-2], "coord"
    if known_unit(name) is not None:
        return name, "coord"
    return name, "other"


def _load_opensim(
    path: Path,
    quantities: Sequence[str] | None,
    body_mass: float | None,
    in_degrees: bool | None,
    half_cycle: bool,
) -> tuple[dict[str, ReferenceCurve], list[str], float | None]:
    text = path.read_text(encoding="utf-8", errors="replace").splitlines()
    if not any(line.strip() for line in text):
        raise ReferenceError_(f"reference {path}: empty file")
    try:
        end = next(i for i, line in enumerate(text) if line.strip().lower() == "endheader")
    except StopIteration:
        raise ReferenceError_(
            f"reference {path}: no 'endheader' line (not an OpenSim file?)"
        ) from None
    header: dict[str, str] = {}
    for line in text[:end]:
        if "=" in line:
            k, _, v = line.partition("=")
            header[k.strip().lower()] = v.strip()
    file_deg = header.get("indegrees")
    if file_deg is not None:
        if file_deg.lower() not in ("yes", "no"):
            raise ReferenceError_(
                f"reference {path}: inDegrees must be yes or no; got {file_deg!r}"
            )
        deg = file_deg.lower() == "yes"
        if in_degrees is not None and in_degrees != deg:
            raise ReferenceError_(
                f"reference {path}: header says inDegrees={file_deg} but in_degrees={in_degrees}"
            )
    elif in_degrees is None:
        raise ReferenceError_(
            f"reference {path}: the header has no inDegrees line; pass in_degrees=True or False"
        )
    else:
        deg = bool(in_degrees)
    body = [line for line in text[end + 1:] if line.strip()]
    if not body:
        raise ReferenceError_(f"reference {path}: no column names after 'endheader'")
    names = body[0].split("\t") if "\t" in body[0] else body[0].split()
    names = [n.strip() for n in names]
    while names and names[-1] == "":
        names.pop()
    if "time" not in names:
        raise ReferenceError_(f"reference {path}: missing column time")
    data_lines = body[1:]
    if not data_lines:
        raise ReferenceError_(f"reference {path}: empty file (no data rows)")
    if "nrows" in header and header["nrows"].isdigit() and int(header["nrows"]) != len(data_lines):
        raise ReferenceError_(
            f"reference {path}: header says nRows={header['nrows']} but there are "
            f"{len(data_lines)} data rows"
        )
    table = np.empty((len(data_lines), len(names)))
    for i, line in enumerate(data_lines):
        cells = line.split()
        if len(cells) != len(names):
            raise ReferenceError_(
                f"reference {path}: data row {i + 1} has {len(cells)} values, expected {len(names)}"
            )
        for j, cell in enumerate(cells):
            try:
                v = float(cell)
            except ValueError:
                v = float("nan")
            if not math.isfinite(v):
                raise ReferenceError_(
                    f"reference {path}: column {names[j]!r} has a non-numeric or NaN value "
                    f"{cell!r} in data row {i + 1}"
                )
            table[i, j] = v
    t = table[:, names.index("time")]
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise ReferenceError_(f"reference {path}: time must be strictly increasing (>= 2 rows)")

    series: dict[str, np.ndarray] = {}
    column_of: dict[str, str] = {}
    available: list[str] = []
    speed = None
    for j, col in enumerate(names):
        if col == "time":
            continue
        q, kind = _opensim_name(col)
        if q is not None and kind != "other":
            available.append(q)
        if q == "pelvis_tx" and speed is None:
            speed = float((table[-1, j] - table[0, j]) / (t[-1] - t[0]))
        if q is None or (quantities is not None and q not in quantities):
            continue
        if kind == "other":
            raise ReferenceError_(_unknown_quantity_message(q, f"reference {path}, column {col!r}"))
        if q in series:
            raise ReferenceError_(
                f"reference {path}: columns {column_of[q]!r} and {col!r} are both {q!r}"
            )
        values = table[:, j].copy()
        if kind == "grf":
            if body_mass is None:
                raise ReferenceError_(
                    f"reference {path}: column {col!r} is a force in N; pass body_mass= (kg) "
                    f"to express it in body weights"
                )
            if not (math.isfinite(body_mass) and body_mass > 0):
                raise ReferenceError_(
                    f"reference {path}: body_mass must be > 0 kg; got {body_mass}"
                )
            values /= body_mass * GRAVITY
        elif known_unit(q) == "deg" and not deg:
            values = np.degrees(values)
        series[q] = values
        column_of[q] = col
    if not series and quantities is None:
        raise ReferenceError_(f"reference {path}: no reference quantities among its columns")

    if not half_cycle:
        percent = 100.0 * (t - t[0]) / (t[-1] - t[0])
        curves = {q: ReferenceCurve(q, known_unit(q) or "", percent, v) for q, v in series.items()}
        return curves, available, speed
    return _complete_half_cycle(path, t, series), available, speed


# Unsided quantities that repeat every half cycle of a symmetric gait.
_HALF_PERIODIC = ("pelvis_tilt", "pelvis_ty", "lumbar_extension")


def _complete_half_cycle(path: Path, t: np.ndarray,
                         series: dict[str, np.ndarray]) -> dict[str, ReferenceCurve]:
    half = 50.0 * (t - t[0]) / (t[-1] - t[0])
    inner = slice(1, -1)  # the other half's 0 % and 50 % duplicate this half's 50 % and 100 %
    percent = np.concatenate([half, 50.0 + half[inner]])
    curves: dict[str, ReferenceCurve] = {}
    for q, v in series.items():
        base = q[:-2] if q.endswith("_l") and q[:-2] in _SIDED else q
        if base in _SIDED:
            other = f"{base}_l" if q == base else base
            if other not in series:
                raise ReferenceError_(
                    f"reference {path}: half_cycle needs both legs of {base!r} to complete the "
                    f"cycle; {other!r} is missing"
                )
            second = series[other][inner]
            if base == "grf_ml":  # global +z is lateral for the right foot, medial for the left
                second = -second
        elif q in _HALF_PERIODIC:
            second = v[inner]
        elif q == "pelvis_tx":
            second = v[inner] + (v[-1] - v[0])
        else:
            raise ReferenceError_(
                f"reference {path}: half_cycle cannot complete {q!r} by left/right symmetry"
            )
        curves[q] = ReferenceCurve(q, known_unit(q) or "", percent, np.concatenate([v, second]))
    return curves


# ------------------------------------------------------------ model mapping
class ModelCurve(NamedTuple):
    """A reference curve in model units: ``model = scale * reference + offset``."""

    signal: str
    channel: str
    mean: np.ndarray
    sd: np.ndarray | None


def _convert(value: np.ndarray, src: str, dst: str) -> np.ndarray:
    if src == dst:
        return value
    return value * _CONVERSIONS[(src, dst)]


def model_curves(reference: Reference, model: Model) -> dict[str, ModelCurve]:
    """Every reference curve mapped onto ``model``'s signals, by quantity.

    For each quantity the model's :class:`~paretogait.interfaces.ReferenceMap`
    gives ``signal``, ``channel``, ``unit``, ``scale`` and ``offset``: the
    mean is converted from the reference's unit to ``unit`` (deg <-> rad, m
    <-> mm; equal units otherwise), then ``scale * mean + offset``; the SD is
    converted and multiplied by ``|scale|``.  Values stay on the reference's
    percent grid.

    Raises :class:`ReferenceError_` when the model maps a quantity of the
    reference to no signal (listing what it maps), when a unit cannot be
    converted, or when a map names a signal/channel the model lacks.
    """
    name = model.plugin_name or type(model).__name__
    maps = model.reference_maps()
    unknown = [q for q in reference if q not in maps]
    if unknown:
        raise ReferenceError_(
            f"model {name!r} maps no signal to reference "
            f"quantit{'y' if len(unknown) == 1 else 'ies'} {', '.join(unknown)}; "
            f"it maps: {', '.join(sorted(maps)) or '(none)'}"
        )
    signals = model.signals()
    out: dict[str, ModelCurve] = {}
    for q in reference:
        curve = reference.get(q)
        rmap = maps[q]
        info = signals.get(rmap.signal)
        if info is None or rmap.channel not in info.labels:
            raise ReferenceError_(
                f"model {name!r}: the reference map of {q!r} names signal {rmap.signal!r} "
                f"channel {rmap.channel!r}, which the model does not provide"
            )
        src, dst = curve.unit, _canonical_unit(rmap.unit)
        if src != dst and (src, dst) not in _CONVERSIONS:
            raise ReferenceError_(
                f"model {name!r}: cannot convert {q!r} from {src!r} to {dst!r}; known "
                f"conversions: {', '.join(f'{a}->{b}' for a, b in _CONVERSIONS)}"
            )
        mean = rmap.scale * _convert(np.array(curve.mean), src, dst) + rmap.offset
        sd = None if curve.sd is None else abs(rmap.scale) * _convert(np.array(curve.sd), src, dst)
        out[q] = ModelCurve(rmap.signal, rmap.channel, mean, sd)
    return out
