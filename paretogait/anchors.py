"""Anchors once per problem: where a study's utopia/nadir normalisation comes from.

The anchor solves of a study (``[normalization] kind = "anchors"``: one
single-objective solve per objective) depend only on the lower-level problem:
the model, the objectives and the solver with their settings, and the plugin
distributions' versions.  Their hash is the **anchor token**
(:func:`anchor_token`).  A study that needs anchors takes them, in this order,

1. from its own file (a resumed study);
2. from the study file named by ``[normalization] anchors_from`` (an earlier
   study of the same problem; its anchor token must match);
3. from the user cache, ``anchors/<token>.json`` in the project's cache
   folder (:func:`paretogait.diskcache.cache_dir`: ``$PARETOGAIT_CACHE_DIR``,
   default ``$XDG_CACHE_HOME/paretogait``, else ``~/.cache/paretogait``),
   unless ``[normalization] cache = false``;
4. by solving them; the result is then written to the cache.

The study file records which (``/normalization`` attribute ``source``:
``"solved"``, ``"study:<path>"`` or ``"cache:<path>"``).
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from paretogait import diskcache
from paretogait.errors import ConfigError
from paretogait.interfaces import Normalization

__all__ = ["anchor_token", "from_study", "read_cached", "write_cached"]


def anchor_token(plugins: list[dict[str, Any]]) -> str:
    """Hash of what the anchor solves depend on: model, objectives, solver (with versions)."""
    keep = [
        {k: r.get(k) for k in ("family", "name", "distribution", "version", "params")}
        for r in plugins if r.get("family") in ("models", "objectives", "solvers")
    ]
    text = json.dumps(keep, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _cache_file(token: str) -> Path:
    return diskcache.cache_dir() / "anchors" / f"{token}.json"


def read_cached(token: str, n_obj: int) -> tuple[Normalization, str] | None:
    """The cached anchors of ``token`` and the cache file's path, or ``None``.

    An unreadable or mismatched cache entry is ignored (the anchors are then
    solved again and the entry rewritten).
    """
    path = _cache_file(token)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        utopia = np.asarray(data["utopia"], dtype=float)
        nadir = np.asarray(data["nadir"], dtype=float)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if data.get("token") != token or utopia.shape != (n_obj,) or nadir.shape != (n_obj,) \
            or not (np.all(np.isfinite(utopia)) and np.all(np.isfinite(nadir))):
        return None
    return Normalization(utopia, nadir), str(path)


def write_cached(token: str, norm: Normalization, anchors_F: np.ndarray, study: str) -> Path | None:
    """Store anchors in the user cache (atomically); ``None`` when the cache is not writable."""
    path = _cache_file(token)
    data = {
        "token": token,
        "utopia": np.asarray(norm.utopia, dtype=float).tolist(),
        "nadir": np.asarray(norm.nadir, dtype=float).tolist(),
        "anchors_F": np.asarray(anchors_F, dtype=float).tolist(),
        "study": study,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    try:
        diskcache.write_atomic(path, json.dumps(data, indent=1).encode("utf-8"))
    except OSError:
        return None
    return path


def from_study(path: Path, token: str, n_obj: int) -> Normalization:
    """The anchor normalisation stored in an earlier study file of the same problem."""
    from paretogait.storage import StudyStore

    with StudyStore.open(path, "r") as store:
        attrs = store.attrs
        norm = store.read_normalization()
        kind = store.normalization_kind()
    theirs = str(attrs.get("anchor_token", ""))
    if theirs != token:
        raise ConfigError(
            f"normalization.anchors_from: {path} is a study of another lower-level problem "
            f"(anchor token {theirs or 'missing'}, this study's {token}): its anchors do not apply"
        )
    if norm is None or kind != "anchors" or np.asarray(norm.utopia).shape != (n_obj,):
        raise ConfigError(f"normalization.anchors_from: {path} holds no anchor normalisation")
    return norm
