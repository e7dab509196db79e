"""The HDF5 study store (schema documented in ``docs/storage.md``).

One process writes a study file: the study runner.  Workers return records.
Every evaluation is appended and the file flushed before the next one is
stored, so a study killed at any time keeps every evaluation that was
stored before the kill.  The write protocol makes that hold even if the
kill lands in the middle of an append:

1. ragged arrays (trajectories, cycle signals, warm-start solutions) are
   appended to their datasets, and their index rows written;
2. the evaluation's row is written to every column of ``/evaluations``;
3. the ``n_committed`` attributes are updated, ``/ragged_index``'s first and
   ``/evaluations``' last, and the file flushed.

Readers only look at the first ``n_committed`` rows; a writer that opens a
file truncates whatever lies beyond them (a half-written append), and drops
committed index rows of an evaluation that is not committed (a kill between
the two ``n_committed`` updates), whose ``eval_id`` a later evaluation may
reuse.

Attributes written while a study runs (the ``labels`` and ``unit`` of a
ragged dataset) are fixed-length strings, like the text columns.

Layout: root attributes (``format``, ``schema_version``, versions, the study
file text, plugins), ``/normalization``, ``/evaluations/<column>``,
``/ragged/<group>/<name>`` with ``/ragged_index/<column>``, ``/pareto``.
"""

from __future__ import annotations

import json
import os
import re
import socket
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Self

import numpy as np

from paretogait.errors import SchemaVersionError, StoreError
from paretogait.interfaces import Normalization
from paretogait.pareto import non_dominated
from paretogait.records import Evaluation, SolveResult, Trajectory

__all__ = [
    "FORMAT",
    "SCHEMA_VERSION",
    "BestEvaluation",
    "StoredStudy",
    "StudyStore",
    "check_header",
    "check_integrity",
    "open_study",
    "remove_empty_study",
    "worker_id",
]

SCHEMA_VERSION = 1
FORMAT = "paretogait-study"

#: Text columns are fixed-length UTF-8 (no variable-length strings: those live
#: in HDF5's global heap, which a kill in the middle of a write can leave
#: inconsistent).  Longer text is cut at a character boundary.
_TEXT_BYTES = {"state": 16, "role": 16, "status": 64, "message": 1024, "worker": 96, "name": 128}


def worker_id() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _h5py():
    import h5py

    return h5py


def _text_dtype(name: str) -> Any:
    import h5py

    return h5py.string_dtype("utf-8", _TEXT_BYTES[name])


def _fit(text: str, name: str) -> bytes:
    raw = str(text).encode("utf-8")
    limit = _TEXT_BYTES[name]
    if len(raw) <= limit:
        return raw
    return raw[: limit - 3].decode("utf-8", "ignore").encode("utf-8") + b"..."


#: Scalar columns of /evaluations: name -> dtype kind ("i", "f", "s").
_SCALAR_COLUMNS = {
    "eval_id": "i",
    "state": "s",
    "role": "s",
    "status": "s",
    "message": "s",
    "iterations": "i",
    "wall_time": "f",
    "worker": "s",
    "seed": "i",
    "distance": "f",
    "timestamp": "f",
}
#: ``SolveResult.info`` keys: stored as ragged arrays ``info/<key>``, so a key
#: must be a plain name that fits the index's ``name`` column.
_INFO_KEY = re.compile(r"^[A-Za-z0-9_.\-]{1,100}$")

#: Vector columns: name -> width attribute.
_VECTOR_COLUMNS = {"w": "n_obj", "F": "n_obj", "F_norm": "n_obj", "deviations": "n_dev"}


def _csv_rows(st: StoredStudy, info: dict[int, dict[str, float]]) -> tuple[list[str], list[list]]:
    cols = st.columns
    info_keys = sorted({k for figures in info.values() for k in figures})
    best = st.best()
    header = ["eval_id", "role", "state", "best"]
    header += [f"w_{n}" for n in st.objective_names] + [f"F_{n}" for n in st.objective_names]
    header += [f"Fnorm_{n}" for n in st.objective_names] + [f"dev_{m}" for m in st.metric_labels]
    header += ["status", "message", "iterations", "wall_time", "worker", "seed", "distance"]
    header += [f"info_{k}" for k in info_keys]
    rows = []
    for i in range(st.n):
        figures = info.get(int(cols["eval_id"][i]), {})
        rows.append(
            [cols["eval_id"][i], cols["role"][i], cols["state"][i],
             int(best is not None and best.row == i), *cols["w"][i],
             *cols["F"][i], *cols["F_norm"][i], *cols["deviations"][i], cols["status"][i],
             cols["message"][i], cols["iterations"][i], cols["wall_time"][i],
             cols["worker"][i], cols["seed"][i], cols["distance"][i],
             *[figures.get(k, "") for k in info_keys]]
        )
    return header, rows


@dataclass(frozen=True)
class BestEvaluation:
    """The best evaluation of a study (see :meth:`StoredStudy.best`)."""

    eval_id: int
    row: int
    w: np.ndarray
    deviations: np.ndarray
    #: The summed deviation (seed 000, equation 4).
    dev: float


@dataclass
class StoredStudy:
    """Arrays read from a study file (only committed rows)."""

    attrs: dict[str, Any]
    columns: dict[str, np.ndarray]
    normalization: Normalization | None
    pareto_objective: np.ndarray
    pareto_deviation: np.ndarray
    #: True when another process held the file open for writing (a running
    #: study) and it was read without HDF5 file locking.
    being_written: bool = False
    #: The file it was read from (``None`` for a study built in memory).
    path: Path | None = None
    #: Where the normalisation came from (``solved``, ``study:<path>``, ``cache:<path>``...).
    normalization_source: str = ""

    @property
    def n(self) -> int:
        return len(self.columns["eval_id"])

    @property
    def objective_names(self) -> list[str]:
        return list(json.loads(self.attrs["objective_names"]))

    @property
    def metric_labels(self) -> list[str]:
        return list(json.loads(self.attrs["metric_labels"]))

    def rows(self, role: str | None = None) -> np.ndarray:
        roles = self.columns["role"]
        return np.arange(self.n) if role is None else np.flatnonzero(roles == role)

    def to_dataframe(self, *, fit: bool = False) -> Any:
        """One row per evaluation as a ``pandas.DataFrame`` (:func:`paretogait.analysis.to_dataframe`)."""
        from paretogait.analysis import to_dataframe

        return to_dataframe(self, fit=fit)

    def cycles(self, eval_id: int, *, tidy: bool = False) -> Any:
        """The full-cycle curves of one evaluation (:func:`paretogait.analysis.cycles`)."""
        from paretogait.analysis import cycles

        return cycles(self, eval_id, tidy=tidy)

    def to_csv(self, folder: str | Path,
               info: dict[int, dict[str, float]] | None = None) -> tuple[Path, Path]:
        """Write ``evaluations.csv`` (one row per evaluation, ``best`` = 1 on the row
        :meth:`best` picks, ``info_*`` columns for ``info``) and ``pareto.csv``
        (``front,eval_id``) into ``folder``; returns both paths."""
        import csv

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        header, rows = _csv_rows(self, info or {})
        path = folder / "evaluations.csv"
        with path.open("w", newline="", encoding="utf-8") as fh:
            wr = csv.writer(fh)
            wr.writerow(header)
            wr.writerows(rows)
        pareto = folder / "pareto.csv"
        with pareto.open("w", newline="", encoding="utf-8") as fh:
            wr = csv.writer(fh)
            wr.writerow(["front", "eval_id"])
            for front, ids in (("objective", self.pareto_objective),
                               ("deviation", self.pareto_deviation)):
                for e in ids:
                    wr.writerow([front, int(e)])
        return path, pareto

    def best(self) -> BestEvaluation | None:
        """The best evaluation: THE rule, used by the runner, ``study show`` and exports.

        Among the completed search evaluations whose every deviation term is
        finite, the one with the smallest summed deviation ``dev = sum of the
        terms`` (seed 000, equation 4); ties go to the smaller ``eval_id``.
        ``None`` for a study without deviations or without such an evaluation.
        """
        cols = self.columns
        dev = cols["deviations"]
        if dev.ndim != 2 or dev.shape[1] == 0 or self.n == 0:
            return None
        ok = (cols["role"] == "search") & (cols["state"] == "COMPLETE") \
            & np.all(np.isfinite(dev), axis=1)
        rows = np.flatnonzero(ok)
        if rows.size == 0:
            return None
        total = dev[rows].sum(axis=1)
        order = np.lexsort((cols["eval_id"][rows], total))
        r = int(rows[order[0]])
        return BestEvaluation(eval_id=int(cols["eval_id"][r]), row=r,
                              w=np.asarray(cols["w"][r], dtype=float),
                              deviations=np.asarray(dev[r], dtype=float),
                              dev=float(total[order[0]]))


def _decode(arr: Any) -> np.ndarray:
    a = np.asarray(arr)
    if a.dtype.kind in ("O", "S"):
        return np.array([x.decode("utf-8", "replace") if isinstance(x, bytes) else str(x)
                         for x in a], dtype=object)
    return a


def _attr_text(value: Any) -> str:
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)


def _set_fixed_text(attrs: Any, name: str, text: str) -> None:
    """A fixed-length UTF-8 string attribute (no global heap: safe mid-run)."""
    import h5py

    raw = text.encode("utf-8")
    attrs.create(name, data=np.bytes_(raw), dtype=h5py.string_dtype("utf-8", max(len(raw), 1)))


_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def _is_lock_error(exc: OSError) -> bool:
    """HDF5 could not lock the file: another process holds it open for writing.

    Decided by the errno (EAGAIN from ``flock``) or HDF5's own phrase, never by
    the bare word "lock", which a truncation message also contains
    ("sblock->base_addr").
    """
    return isinstance(exc, BlockingIOError) or "unable to lock file" in str(exc).lower()


def _has_hdf5_signature(path: Path) -> bool:
    """The HDF5 signature at offset 0, 512, 1024, 2048... (where a superblock may start)."""
    size = path.stat().st_size
    with path.open("rb") as fh:
        offset = 0
        while offset + len(_HDF5_SIGNATURE) <= size:
            fh.seek(offset)
            if fh.read(len(_HDF5_SIGNATURE)) == _HDF5_SIGNATURE:
                return True
            offset = 512 if offset == 0 else offset * 2
    return False


def _open_error(path: Path, exc: OSError) -> StoreError:
    """What an HDF5 open error means, in words: not HDF5, truncated, damaged."""
    text = str(exc)
    try:
        size = path.stat().st_size
        signed = _has_hdf5_signature(path)
    except OSError as err:
        return StoreError(f"{path} cannot be read: {err.strerror or err}")
    if size == 0:
        return StoreError(f"{path} is not a paretogait study: the file is empty (0 bytes)")
    if not signed:
        return StoreError(
            f"{path} is not a paretogait study: not a readable HDF5 file (no HDF5 signature)"
        )
    low = text.lower()
    if "truncated file" in low or "bad byte number" in low or "eof" in low:
        m = re.search(r"eof = (\d+).*stored_eof = (\d+)", text)
        detail = (f" (it ends at byte {m.group(1)}, its header says {m.group(2)})" if m
                  else f" ({size} bytes)")
        return StoreError(
            f"{path} is a truncated HDF5 file{detail}: it was cut short (an interrupted copy or "
            f"a full disk); restore it from a complete copy"
        )
    return StoreError(f"{path} is a damaged HDF5 file and cannot be opened ({text})")


def _open_h5(path: Path, mode: str) -> tuple[Any, bool]:
    """Open ``path`` with h5py; returns ``(file, being_written)``.

    A file that another process holds open for writing (a running study)
    cannot be locked: for reading it is opened anyway without HDF5 file
    locking (h5py >= 3.5), for appending the error says so.  Every other
    failure is classified by :func:`_open_error` (empty, not HDF5,
    truncated, damaged, unreadable).
    """
    h5py = _h5py()
    if path.is_dir():
        raise StoreError(f"{path} is a folder, not a study file")
    if not os.access(path, os.R_OK) or (mode != "r" and not os.access(path, os.W_OK)):
        need = "read" if mode == "r" else "read and written"
        raise StoreError(f"{path} cannot be {need} (permission denied)")
    # before HDF5 sees it: HDF5 opened for writing (h5py "a", even "r+") writes a new
    # superblock into a zero-length file, so an empty or non-HDF5 file is refused here
    try:
        size = path.stat().st_size
        signed = size > 0 and _has_hdf5_signature(path)
    except OSError as exc:
        raise StoreError(f"{path} cannot be read: {exc.strerror or exc}") from None
    if size == 0:
        raise StoreError(f"{path} is not a paretogait study: the file is empty (0 bytes)")
    if not signed:
        raise StoreError(
            f"{path} is not a paretogait study: not a readable HDF5 file (no HDF5 signature)"
        )
    try:
        return h5py.File(path, "r" if mode == "r" else "r+"), False
    except OSError as exc:
        if not _is_lock_error(exc):
            raise _open_error(path, exc) from None
        if mode != "r":
            raise StoreError(
                f"{path} is being written by another process (is its study still running?); "
                f"it can be continued once that process has ended"
            ) from None
    try:
        return h5py.File(path, "r", locking=False), True
    except TypeError:  # h5py < 3.5 has no locking argument
        raise StoreError(
            f"{path} is being written by another process (a running study); h5py "
            f"{h5py.__version__} cannot read it meanwhile (h5py >= 3.5 can)"
        ) from None
    except OSError as exc:
        raise StoreError(
            f"{path} is being written by another process (a running study) and cannot be "
            f"read now ({exc})"
        ) from None


def remove_empty_study(path: str | Path) -> None:
    """Delete a study file that holds no completed evaluation (``--restart-empty``).

    Refuses anything else: a file that is not a readable study, one being
    written by a running study, or one with a completed evaluation.
    """
    path = Path(path)
    with StudyStore.open(path, "r") as store:
        if store.being_written:
            raise StoreError(
                f"{path} is being written by another process (is its study still running?); "
                f"not restarting it"
            )
        states = store.read_columns(["state"])["state"]
    done = int(np.sum(states == "COMPLETE"))
    if done:
        raise StoreError(
            f"{path} holds {done} completed evaluation(s); --restart-empty only restarts a study "
            f"file without any (continue it with --resume or choose another --out)"
        )
    path.unlink()


class StudyStore:
    """Reader/writer of one study file.

    ``StudyStore.create(path, ...)`` makes a new file (refusing to overwrite);
    ``StudyStore.open(path, mode="a")`` opens an existing one for appending
    (the runner), ``mode="r"`` for reading.  Use as a context manager.
    """

    def __init__(self, path: Path, h5: Any, mode: str, *, being_written: bool = False) -> None:
        self.path = path
        self.h5 = h5
        self.mode = mode
        #: Opened read-only without file locking while another process writes it.
        self.being_written = being_written
        self._ids: tuple[int, set[int]] | None = None
        self._index: tuple[int, dict[int, list[tuple[str, int, int]]]] | None = None
        #: Pareto fronts kept in memory between appends: name -> (eval_ids, vectors).
        self._fronts: dict[str, tuple[list[int], list[np.ndarray]]] | None = None

    # ----------------------------------------------------------- open/create
    @classmethod
    def create(cls, path: str | Path, *, study_text: str, study_name: str,
               objective_names: Sequence[str], metric_labels: Sequence[str],
               plugins: list[dict[str, Any]], problem_token: str,
               reference_sha256: str = "",
               reference_units: dict[str, str] | None = None,
               anchor_token: str = "") -> StudyStore:
        h5py = _h5py()
        path = Path(path)
        if path.exists():
            raise StoreError(f"{path} already exists; resume it with --resume or choose another --out")
        from paretogait import __version__

        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            h5 = h5py.File(path, "w-")
        except OSError as exc:
            raise StoreError(f"cannot create {path}: {exc.strerror or exc}") from None
        a = h5.attrs
        a["format"] = FORMAT
        a["schema_version"] = SCHEMA_VERSION
        a["paretogait_version"] = __version__
        a["h5py_version"] = h5py.__version__
        a["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        a["study_name"] = study_name
        a["study_text"] = study_text
        a["problem_token"] = problem_token
        a["objective_names"] = json.dumps(list(objective_names))
        a["metric_labels"] = json.dumps(list(metric_labels))
        a["plugins"] = json.dumps(plugins, default=str)
        a["reference_sha256"] = reference_sha256
        a["reference_units"] = json.dumps(dict(reference_units or {}))
        a["anchor_token"] = anchor_token
        n_obj, n_dev = len(objective_names), len(metric_labels)
        ev = h5.create_group("evaluations")
        ev.attrs["n_committed"] = 0
        for name, kind in _SCALAR_COLUMNS.items():
            dtype = _text_dtype(name) if kind == "s" else {"i": "i8", "f": "f8"}[kind]
            ev.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(256,),
                              fletcher32=True)
        for name, width in _VECTOR_COLUMNS.items():
            k = n_obj if width == "n_obj" else n_dev
            # a zero-width column (no metrics) needs an unlimited second axis to be chunked
            ev.create_dataset(name, shape=(0, k), maxshape=(None, k if k else None), dtype="f8",
                              chunks=(256, max(k, 1)), fletcher32=True)
        idx = h5.create_group("ragged_index")
        idx.attrs["n_committed"] = 0
        for name, dtype in (("eval_id", "i8"), ("start", "i8"), ("stop", "i8"),
                            ("name", _text_dtype("name"))):
            idx.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(1024,),
                               fletcher32=True)
        h5.create_group("ragged")
        pareto = h5.create_group("pareto")
        for name in ("objective", "deviation"):
            pareto.create_dataset(name, shape=(0,), maxshape=(None,), dtype="i8", chunks=(256,),
                                  fletcher32=True)
        h5.flush()
        return cls(path, h5, "a")

    @classmethod
    def open(cls, path: str | Path, mode: str = "r") -> StudyStore:
        if mode not in ("r", "a"):
            raise StoreError(
                f"StudyStore.open mode must be 'r' or 'a'; got {mode!r} "
                f"(use StudyStore.create for a new study)"
            )
        path = Path(path)
        if not path.exists():
            raise StoreError(f"study file not found: {path}")
        h5, being_written = _open_h5(path, mode)
        try:
            check_header(path, h5)
            check_integrity(path, h5)
            store = cls(path, h5, mode, being_written=being_written)
            if mode != "r":
                with corrupted_data_errors(path):
                    store._truncate_uncommitted()
        except BaseException:
            h5.close()
            raise
        return store

    def close(self) -> None:
        if self.h5 is not None:
            if self.mode != "r":
                self.h5.flush()
            self.h5.close()
            self.h5 = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------- attrs
    @property
    def attrs(self) -> dict[str, Any]:
        return {k: (v.decode() if isinstance(v, bytes) else v) for k, v in self.h5.attrs.items()}

    @property
    def n_committed(self) -> int:
        return int(self.h5["evaluations"].attrs["n_committed"])

    def write_normalization(self, norm: Normalization, *, kind: str, source: str = "") -> None:
        """``source`` says where anchors came from (``solved``, ``study:...``, ``cache:...``)."""
        if "normalization" in self.h5:
            del self.h5["normalization"]
        g = self.h5.create_group("normalization")
        g.attrs["kind"] = kind
        _set_fixed_text(g.attrs, "source", source or kind)
        g.create_dataset("utopia", data=np.asarray(norm.utopia, dtype=float), fletcher32=True)
        g.create_dataset("nadir", data=np.asarray(norm.nadir, dtype=float), fletcher32=True)
        self.h5.flush()

    def normalization_kind(self) -> str:
        if "normalization" not in self.h5:
            return ""
        return _attr_text(self.h5["normalization"].attrs.get("kind", ""))

    def normalization_source(self) -> str:
        """Where the normalisation came from (``""`` for files written before it was recorded)."""
        if "normalization" not in self.h5:
            return ""
        return _attr_text(self.h5["normalization"].attrs.get("source", ""))

    def read_normalization(self) -> Normalization | None:
        if "normalization" not in self.h5:
            return None
        g = self.h5["normalization"]
        return Normalization(np.asarray(g["utopia"]), np.asarray(g["nadir"]))

    # ---------------------------------------------------------------- append
    def _truncate_uncommitted(self) -> None:
        ev = self.h5["evaluations"]
        n = int(ev.attrs["n_committed"])
        for name in list(_SCALAR_COLUMNS) + list(_VECTOR_COLUMNS):
            if ev[name].shape[0] != n:
                ev[name].resize(n, axis=0)
        idx = self.h5["ragged_index"]
        m = int(idx.attrs["n_committed"])
        for name in ("eval_id", "start", "stop", "name"):
            if idx[name].shape[0] != m:
                idx[name].resize(m, axis=0)
        # index rows of an evaluation that was never committed (a kill between the
        # two n_committed updates): its eval_id may be reused by a later evaluation
        keep = np.isin(np.asarray(idx["eval_id"][:m]), np.asarray(ev["eval_id"][:n]))
        if not keep.all():
            rows = np.flatnonzero(keep)
            for name in ("eval_id", "start", "stop", "name"):
                kept = idx[name][:m][rows]
                idx[name].resize(len(rows), axis=0)
                if len(rows):
                    idx[name][:] = kept
            m = len(rows)
            idx.attrs["n_committed"] = m
        names = _decode(idx["name"][:m])
        stops = np.asarray(idx["stop"][:m])
        for path in self._ragged_paths():
            sel = stops[names == path]
            end = int(sel.max()) if sel.size else 0
            ds = self.h5["ragged"][path]
            if ds.shape[1] != end:
                ds.resize(end, axis=1)
        self._write_pareto()
        self.h5.flush()

    def _ragged_paths(self) -> list[str]:
        out: list[str] = []
        self.h5["ragged"].visititems(
            lambda name, obj: out.append(name) if hasattr(obj, "shape") else None
        )
        return out

    def _append_ragged(self, path: str, data: np.ndarray, labels: Sequence[str] | None,
                       unit: str | None) -> tuple[int, int]:
        data = np.atleast_2d(np.asarray(data, dtype=float))
        group = self.h5["ragged"]
        if path not in group:
            ds = group.create_dataset(path, shape=(data.shape[0], 0), maxshape=(data.shape[0], None),
                                      dtype="f8", chunks=(data.shape[0], 4096), fletcher32=True)
            if labels is not None:
                _set_fixed_text(ds.attrs, "labels", json.dumps(list(labels)))
            if unit is not None:
                _set_fixed_text(ds.attrs, "unit", unit)
        ds = group[path]
        if ds.shape[0] != data.shape[0]:
            raise StoreError(
                f"ragged array {path!r} has {ds.shape[0]} channels in the file and {data.shape[0]} now"
            )
        start = ds.shape[1]
        ds.resize(start + data.shape[1], axis=1)
        ds[:, start:] = data
        return start, start + data.shape[1]

    def append(self, ev: Evaluation, *, store_trajectory: bool = True) -> None:
        """Append one evaluation and flush (see the module docstring for the protocol)."""
        if self.mode == "r":
            raise StoreError(f"{self.path} is open read-only")
        result = ev.result
        info = _check_info(result.info)
        index_rows: list[tuple[int, int, int, str]] = []

        def put(path: str, data: np.ndarray, labels: Sequence[str] | None = None,
                unit: str | None = None) -> None:
            start, stop = self._append_ragged(path, data, labels, unit)
            index_rows.append((ev.eval_id, start, stop, path))

        traj = result.trajectory
        if store_trajectory and traj is not None:
            put("trajectory/time", traj.time[None, :], unit="s")
            for name, arr in traj.signals.items():
                put(f"trajectory/{name}", arr, traj.labels.get(name), traj.units.get(name))
            if traj.percent is not None:
                put("cycle/percent", traj.percent[None, :], unit="%")
                for name, arr in traj.cycle.items():
                    put(f"cycle/{name}", arr, traj.labels.get(name), traj.units.get(name))
        for name, arr in result.solution.items():
            put(f"solution/{name}", np.asarray(arr, dtype=float).ravel()[None, :])
        for key, value in info.items():
            put(f"info/{key}", np.array([[value]]))

        idx = self.h5["ragged_index"]
        m = int(idx.attrs["n_committed"])
        if index_rows:
            k = len(index_rows)
            for col in ("eval_id", "start", "stop", "name"):
                idx[col].resize(m + k, axis=0)
            idx["eval_id"][m:] = [r[0] for r in index_rows]
            idx["start"][m:] = [r[1] for r in index_rows]
            idx["stop"][m:] = [r[2] for r in index_rows]
            idx["name"][m:] = [_fit(r[3], "name") for r in index_rows]

        g = self.h5["evaluations"]
        n = int(g.attrs["n_committed"])
        n_obj = g["w"].shape[1]
        n_dev = g["deviations"].shape[1]
        F = np.full(n_obj, np.nan)
        Fn = np.full(n_obj, np.nan)
        if result.state == "COMPLETE":
            F[:] = result.F
            if result.F_norm is not None:
                Fn[:] = result.F_norm
        dev = np.full(n_dev, np.nan)
        if len(ev.deviations):
            dev[:] = ev.deviations
        row: dict[str, Any] = {
            "eval_id": ev.eval_id,
            "state": result.state,
            "role": ev.role,
            "status": result.status,
            "message": result.message,
            "iterations": int(result.iterations),
            "wall_time": float(result.wall_time),
            "worker": ev.worker,
            "seed": int(ev.seed),
            "distance": float(traj.distance) if traj is not None else np.nan,
            "timestamp": time.time(),
            "w": ev.w,
            "F": F,
            "F_norm": Fn,
            "deviations": dev,
        }
        for name in _TEXT_BYTES:
            if name in row:
                row[name] = _fit(row[name], name)
        for name, value in row.items():
            ds = g[name]
            ds.resize(n + 1, axis=0)
            ds[n] = value
        # commit: the attributes are the last thing written before the flush, the
        # evaluations' count last of all (see _truncate_uncommitted for a kill in between)
        if index_rows:
            idx.attrs["n_committed"] = m + len(index_rows)
        g.attrs["n_committed"] = n + 1
        self._update_pareto(ev, F, dev)
        self.h5.flush()
        if self._ids is not None and self._ids[0] == n:
            self._ids[1].add(int(ev.eval_id))
            self._ids = (n + 1, self._ids[1])
        if self._index is not None and self._index[0] == m:
            table = self._index[1]
            for e, a, b, path in index_rows:
                table.setdefault(int(e), []).append((path, a, b))
            self._index = (m + len(index_rows), table)

    def _write_pareto(self) -> None:
        """Recompute both Pareto fronts from every committed row (on open for appending)."""
        cols = self.read_columns(["eval_id", "state", "role", "F", "deviations"])
        ok = np.flatnonzero((cols["state"] == "COMPLETE") & (cols["role"] == "search"))
        fronts: dict[str, tuple[list[int], list[np.ndarray]]] = {}
        for name, values in (("objective", cols["F"]), ("deviation", cols["deviations"])):
            if values.shape[1] and ok.size:
                rows = ok[non_dominated(values[ok])]
            else:
                rows = np.zeros(0, dtype=int)
            fronts[name] = ([int(e) for e in cols["eval_id"][rows]],
                            [np.asarray(values[r], dtype=float) for r in rows])
        self._fronts = fronts
        for name in fronts:
            self._store_front(name)

    def _store_front(self, name: str) -> None:
        assert self._fronts is not None
        ids = self._fronts[name][0]
        ds = self.h5["pareto"][name]
        ds.resize(len(ids), axis=0)
        if len(ids):
            ds[:] = np.asarray(ids, dtype=int)

    def _update_pareto(self, ev: Evaluation, F: np.ndarray, dev: np.ndarray) -> None:
        """Add one appended evaluation to the fronts (no recomputation over the file).

        The same rule as :func:`paretogait.pareto.non_dominated`: completed
        search evaluations with finite values; a point enters unless a front
        member dominates it, and pushes out the members it dominates;
        duplicates are all kept.
        """
        if self._fronts is None:
            self._write_pareto()
            return
        if ev.role != "search" or ev.result.state != "COMPLETE":
            return
        for name, v in (("objective", F), ("deviation", dev)):
            v = np.asarray(v, dtype=float)
            if v.size == 0 or not np.all(np.isfinite(v)):
                continue
            ids, vecs = self._fronts[name]
            if vecs:
                P = np.array(vecs)
                if np.any(np.all(P <= v, axis=1) & np.any(P < v, axis=1)):
                    continue
                keep = ~(np.all(v <= P, axis=1) & np.any(v < P, axis=1))
                ids = [e for e, k in zip(ids, keep) if k]
                vecs = [x for x, k in zip(vecs, keep) if k]
            ids.append(int(ev.eval_id))  # fronts list eval_ids in row order
            vecs.append(v)
            self._fronts[name] = (ids, vecs)
            self._store_front(name)

    # ------------------------------------------------------------------ read
    def read_columns(self, names: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        g = self.h5["evaluations"]
        n = int(g.attrs["n_committed"])
        names = list(names) if names is not None else list(_SCALAR_COLUMNS) + list(_VECTOR_COLUMNS)
        with corrupted_data_errors(self.path):
            return {name: _decode(g[name][:n]) for name in names}

    def read(self) -> StoredStudy:
        p = self.h5["pareto"]
        with corrupted_data_errors(self.path):
            return self._read(p)

    def _read(self, p: Any) -> StoredStudy:
        return StoredStudy(
            attrs=self.attrs,
            columns=self.read_columns(),
            normalization=self.read_normalization(),
            pareto_objective=np.asarray(p["objective"][:]),
            pareto_deviation=np.asarray(p["deviation"][:]),
            being_written=self.being_written,
            path=self.path,
            normalization_source=self.normalization_source(),
        )

    def _committed_ids(self) -> set[int]:
        n = self.n_committed
        if self._ids is None or self._ids[0] != n:
            self._ids = (n, set(self.read_columns(["eval_id"])["eval_id"].tolist()))
        return self._ids[1]

    def _ragged_index(self) -> dict[int, list[tuple[str, int, int]]]:
        """``eval_id -> [(path, start, stop)]`` of every committed evaluation.

        Read in bulk, once (each index column in one read), and kept up to
        date by :meth:`append`: reading one evaluation's ragged data never
        scans the index again.
        """
        m = int(self.h5["ragged_index"].attrs["n_committed"])
        if self._index is not None and self._index[0] == m:
            return self._index[1]
        idx = self.h5["ragged_index"]
        committed = self._committed_ids()
        ids = np.asarray(idx["eval_id"][:m])
        starts = np.asarray(idx["start"][:m])
        stops = np.asarray(idx["stop"][:m])
        raw = np.asarray(idx["name"][:m])
        names = {}
        table: dict[int, list[tuple[str, int, int]]] = {}
        for e, a, b, nm in zip(ids.tolist(), starts.tolist(), stops.tolist(), raw.tolist()):
            if e not in committed:
                continue
            name = names.get(nm)
            if name is None:
                name = names[nm] = nm.decode("utf-8", "replace") if isinstance(nm, bytes) \
                    else str(nm)
            table.setdefault(e, []).append((name, a, b))
        self._index = (m, table)
        return table

    def _ragged_for(self, eval_id: int) -> Iterator[tuple[str, int, int]]:
        if eval_id not in self._committed_ids():
            return  # not a committed evaluation (its index rows, if any, are left over)
        yield from self._ragged_index().get(int(eval_id), [])

    def has_solution(self, eval_id: int) -> bool:
        """True when the evaluation stored a warm-start solution."""
        return any(p.startswith("solution/") for p, _, _ in self._ragged_for(eval_id))

    def read_solution(self, eval_id: int) -> dict[str, np.ndarray]:
        out = {}
        for path, a, b in self._ragged_for(eval_id):
            if path.startswith("solution/"):
                out[path.split("/", 1)[1]] = np.asarray(self.h5["ragged"][path][0, a:b])
        return out

    def read_info(self, eval_id: int) -> dict[str, float]:
        """The ``SolveResult.info`` figures of an evaluation (``{}`` when it reported none)."""
        out = {}
        for path, a, _ in self._ragged_for(eval_id):
            if path.startswith("info/"):
                out[path.split("/", 1)[1]] = float(self.h5["ragged"][path][0, a])
        return out

    def read_report(self, eval_id: int) -> dict[str, dict[str, dict[str, float]]]:
        """Per-quantity deviation figures of an evaluation: ``{label: {quantity: {figure: v}}}``.

        Read from the ``info`` figures ``dev.<label>.<quantity>.<figure>`` the
        runner stores (see ``Metric.report``); ``{}`` when there are none.
        """
        out: dict[str, dict[str, dict[str, float]]] = {}
        for key, value in self.read_info(eval_id).items():
            parts = key.split(".")
            if len(parts) == 4 and parts[0] == "dev":
                out.setdefault(parts[1], {}).setdefault(parts[2], {})[parts[3]] = value
        return out

    def read_info_table(self) -> dict[int, dict[str, float]]:
        """``read_info`` of every committed evaluation that reported info, by ``eval_id``."""
        ragged = self.h5["ragged"]
        data: dict[str, np.ndarray] = {}
        out: dict[int, dict[str, float]] = {}
        for e, pieces in self._ragged_index().items():
            for path, a, _ in pieces:
                if path.startswith("info/"):
                    arr = data.get(path)
                    if arr is None:
                        arr = data[path] = np.asarray(ragged[path][0])
                    out.setdefault(e, {})[path.split("/", 1)[1]] = float(arr[a])
        return out

    def read_solutions(self) -> dict[int, dict[str, np.ndarray]]:
        """The warm-start solutions of every committed evaluation, read in bulk."""
        ragged = self.h5["ragged"]
        data: dict[str, np.ndarray] = {}
        out: dict[int, dict[str, np.ndarray]] = {}
        for e, pieces in self._ragged_index().items():
            for path, a, b in pieces:
                if path.startswith("solution/"):
                    arr = data.get(path)
                    if arr is None:
                        arr = data[path] = np.asarray(ragged[path][0])
                    out.setdefault(e, {})[path.split("/", 1)[1]] = arr[a:b].copy()
        return out

    def read_trajectory(self, eval_id: int) -> Trajectory | None:
        """The stored trajectory of an evaluation, or ``None`` when none was stored."""
        pieces = {p: (a, b) for p, a, b in self._ragged_for(eval_id)
                  if p.startswith(("trajectory/", "cycle/"))}
        if "trajectory/time" not in pieces:
            return None
        ragged = self.h5["ragged"]

        def get(path: str) -> np.ndarray:
            a, b = pieces[path]
            return np.asarray(ragged[path][:, a:b])

        signals, cycle, labels, units = {}, {}, {}, {}
        for path in pieces:
            group, name = path.split("/", 1)
            ds = ragged[path]
            if "labels" in ds.attrs:
                labels[name] = tuple(json.loads(_attr_text(ds.attrs["labels"])))
            if "unit" in ds.attrs:
                units[name] = _attr_text(ds.attrs["unit"])
            if group == "trajectory" and name != "time":
                signals[name] = get(path)
            elif group == "cycle" and name != "percent":
                cycle[name] = get(path)
        cols = self.read_columns(["eval_id", "distance"])
        row = np.flatnonzero(cols["eval_id"] == eval_id)
        distance = float(cols["distance"][row[0]]) if row.size else float("nan")
        percent = get("cycle/percent")[0] if "cycle/percent" in pieces else None
        units.pop("time", None)
        units.pop("percent", None)
        return Trajectory(time=get("trajectory/time")[0], signals=signals, distance=distance,
                          labels=labels, units=units, percent=percent, cycle=cycle)

    def read_result(self, row: int, columns: dict[str, np.ndarray] | None = None) -> SolveResult:
        """A slim :class:`SolveResult` of a stored row (solution, no trajectory)."""
        cols = columns if columns is not None else self.read_columns()
        state = str(cols["state"][row])
        result = SolveResult(
            state="COMPLETE" if state == "COMPLETE" else "FAIL",
            F=np.asarray(cols["F"][row], dtype=float) if state == "COMPLETE" else np.array([]),
            status=str(cols["status"][row]),
            message=str(cols["message"][row]),
            iterations=int(cols["iterations"][row]),
            wall_time=float(cols["wall_time"][row]),
            F_norm=np.asarray(cols["F_norm"][row], dtype=float) if state == "COMPLETE" else None,
        )
        result.solution = self.read_solution(int(cols["eval_id"][row]))
        result.info = self.read_info(int(cols["eval_id"][row]))
        return result


def _check_info(info: Any) -> dict[str, float]:
    """``SolveResult.info`` as stored, checked before anything is written."""
    out: dict[str, float] = {}
    for key, value in dict(info or {}).items():
        if not isinstance(key, str) or not _INFO_KEY.match(key):
            raise StoreError(
                f"SolveResult.info key {key!r} cannot be stored: use 1 to 100 letters, digits, "
                f"'_', '.' or '-'"
            )
        try:
            out[key] = float(value)
        except (TypeError, ValueError):
            raise StoreError(
                f"SolveResult.info[{key!r}] must be a number; got {value!r}"
            ) from None
    return out


def _int_attr(path: Path, attrs: Any, name: str, where: str) -> int:
    value = attrs.get(name)
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        if isinstance(value, np.generic):
            value = value.item()
        raise StoreError(
            f"{path} is not a readable paretogait study: attribute {where}{name} is not an integer "
            f"(got {value!r}); the file was changed by something else than paretogait"
        )
    return int(value)


def check_header(path: Path, h5: Any) -> None:
    """Raise a :class:`StoreError` saying what to do when ``h5`` is not a readable study."""
    fmt = h5.attrs.get("format")
    fmt = fmt.decode("utf-8", "replace") if isinstance(fmt, bytes) else fmt
    if not isinstance(fmt, str) or fmt != FORMAT:
        raise StoreError(
            f"{path} is an HDF5 file but not a paretogait study (no format = {FORMAT!r} attribute)"
        )
    if "schema_version" not in h5.attrs:
        raise StoreError(f"{path} is not a readable paretogait study: no schema_version attribute")
    version = _int_attr(path, h5.attrs, "schema_version", "")
    if version != SCHEMA_VERSION:
        if version > SCHEMA_VERSION:
            what = "upgrade paretogait (pip install -U paretogait) to read it"
        else:
            what = (
                "recover its study file with `paretogait study export "
                f"{path} --toml study.toml` and run it again with this version"
            )
        raise SchemaVersionError(
            f"{path} uses storage schema {version}; this paretogait reads schema "
            f"{SCHEMA_VERSION}: {what}"
        )
    for group in ("evaluations", "ragged_index", "ragged", "pareto"):
        if group not in h5:
            raise StoreError(f"{path} is not a complete paretogait study: group /{group} is missing")


def _json_names(path: Path, attrs: Any, name: str) -> list[str]:
    raw = attrs.get(name)
    try:
        value = json.loads(_attr_text(raw))
    except (TypeError, ValueError):
        value = None
    if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
        raise StoreError(
            f"{path} is not a readable paretogait study: attribute {name} is not a JSON list "
            f"of names"
        )
    return value


def check_integrity(path: Path, h5: Any) -> None:
    """Cross-check the committed counts against the datasets; refuse, never repair.

    ``n_committed`` of ``/evaluations`` and ``/ragged_index`` must be integers
    no larger than any of their datasets (longer datasets are a half-written
    append, which a writer truncates); the vector columns must be as wide as
    the stored objective names and metric labels.
    """
    bad = f"{path} is a damaged paretogait study"
    for name in ("study_name", "study_text", "paretogait_version", "plugins"):
        if name not in h5.attrs:
            raise StoreError(f"{bad}: attribute {name} is missing")
    n_obj = len(_json_names(path, h5.attrs, "objective_names"))
    n_dev = len(_json_names(path, h5.attrs, "metric_labels"))
    for group, columns in (("evaluations", [*_SCALAR_COLUMNS, *_VECTOR_COLUMNS]),
                           ("ragged_index", ["eval_id", "start", "stop", "name"])):
        g = h5[group]
        n = _int_attr(path, g.attrs, "n_committed", f"/{group} ")
        if n < 0:
            raise StoreError(f"{bad}: /{group} n_committed = {n} is negative")
        for name in columns:
            ds = g.get(name)
            if ds is None or not hasattr(ds, "shape") or len(ds.shape) < 1:
                raise StoreError(f"{bad}: dataset /{group}/{name} is missing")
            if ds.shape[0] < n:
                raise StoreError(
                    f"{bad}: /{group} says {n} committed rows but /{group}/{name} holds "
                    f"{ds.shape[0]}; refusing to read or extend it (restore it from a copy)"
                )
    ev = h5["evaluations"]
    for name, width in _VECTOR_COLUMNS.items():
        k = n_obj if width == "n_obj" else n_dev
        shape = ev[name].shape
        if len(shape) != 2 or shape[1] != k:
            raise StoreError(
                f"{bad}: /evaluations/{name} has shape {shape}, expected (rows, {k})"
            )


@contextmanager
def corrupted_data_errors(path: Path) -> Iterator[None]:
    """An HDF5 read error (a failed Fletcher-32 checksum, a damaged chunk) as a StoreError."""
    try:
        yield
    except OSError as exc:
        raise StoreError(
            f"{path}: stored data is corrupted and cannot be read ({exc}); restore the file "
            f"from a copy"
        ) from None


def open_study(path: str | Path) -> StoredStudy:
    """Read every committed evaluation of a study file."""
    with StudyStore.open(path, "r") as store:
        return store.read()


def read_study_text(path: str | Path) -> str:
    """The study-file text stored in a study (works across schema versions)."""
    path = Path(path)
    if not path.exists():
        raise StoreError(f"study file not found: {path}")
    h5, _ = _open_h5(path, "r")
    with h5:
        fmt = h5.attrs.get("format")
        fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
        if fmt != FORMAT or "study_text" not in h5.attrs:
            raise StoreError(f"{path} is an HDF5 file but not a paretogait study")
        text = h5.attrs["study_text"]
    return text.decode() if isinstance(text, bytes) else str(text)
