"""The persistent, per-user cache folder (compiled NLP derivatives and the like).

What plugins build from a problem and can reuse across processes goes into
one folder: ``$PARETOGAIT_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/paretogait`` (``~/.cache/paretogait``).  Entries are files
named ``<key>.<suffix>`` (in sub-folders per plugin); the files sharing a key form one entry, evicted
together, least recently used first, when the folder grows beyond
``$PARETOGAIT_CACHE_MAX_MB`` (default 1024 MB).  ``PARETOGAIT_CACHE=off``
disables the cache.  ``paretogait cache clear`` empties the folder, ``paretogait
cache info`` shows it.

Entries are never trusted: a reader checks what it loads (versions, checksums)
and rebuilds, with :func:`warn_corrupt`, whatever does not check out.
"""

from __future__ import annotations

import os
import tempfile
import time
import warnings
from pathlib import Path

__all__ = ["CacheWarning", "cache_dir", "clear", "enabled", "enforce_limit", "entries", "max_bytes", "remove_entry",
           "touch", "warn_corrupt", "write_atomic"]

DEFAULT_MAX_MB = 1024.0


class CacheWarning(UserWarning):
    """A cache entry was unusable (missing, truncated, altered) and is rebuilt, or the folder is unusable."""


def enabled() -> bool:
    return os.environ.get("PARETOGAIT_CACHE", "on").strip().lower() not in ("off", "0", "no", "false")


def cache_dir() -> Path:
    """The cache folder (not created here)."""
    env = os.environ.get("PARETOGAIT_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "paretogait"


def max_bytes() -> int:
    raw = os.environ.get("PARETOGAIT_CACHE_MAX_MB", "")
    try:
        mb = float(raw) if raw else DEFAULT_MAX_MB
    except ValueError:
        warnings.warn(f"PARETOGAIT_CACHE_MAX_MB={raw!r} is not a number; using {DEFAULT_MAX_MB:g}",
                      stacklevel=2)
        mb = DEFAULT_MAX_MB
    return int(max(mb, 0.0) * 1024 * 1024)


def entries(folder: Path | None = None) -> dict[str, list[Path]]:
    """The files of the cache by entry key (temporary files excluded)."""
    folder = cache_dir() if folder is None else folder
    out: dict[str, list[Path]] = {}
    if not folder.is_dir():
        return out
    for path in folder.rglob("*"):
        if path.is_file() and not any(part.startswith(".") for part in path.relative_to(folder).parts):
            out.setdefault(path.name.split(".", 1)[0], []).append(path)
    return out


def remove_entry(key: str, folder: Path | None = None) -> None:
    for path in entries(folder).get(key, []):
        path.unlink(missing_ok=True)


def touch(path: Path) -> None:
    """Mark an entry as used (its files' modification times order the eviction)."""
    try:
        os.utime(path)
    except OSError:
        pass


def enforce_limit(folder: Path | None = None, limit: int | None = None) -> list[str]:
    """Evict least recently used entries until the folder holds at most ``limit`` bytes."""
    limit = max_bytes() if limit is None else limit
    groups = entries(folder)
    sized = []
    for key, files in groups.items():
        try:
            stats = [f.stat() for f in files]
        except FileNotFoundError:
            continue
        sized.append((max(s.st_mtime for s in stats), sum(s.st_size for s in stats), key))
    total = sum(s for _, s, _ in sized)
    evicted = []
    for _, size, key in sorted(sized):
        if total <= limit:
            break
        remove_entry(key, folder)
        total -= size
        evicted.append(key)
    return evicted


def clear(folder: Path | None = None) -> tuple[int, int]:
    """Remove every entry (and left-over temporary files); returns (files, bytes) removed."""
    folder = cache_dir() if folder is None else folder
    n = size = 0
    if not folder.is_dir():
        return n, size
    for path in sorted(folder.rglob("*"), reverse=True):
        if path.is_file():
            size += path.stat().st_size
            path.unlink(missing_ok=True)
            n += 1
    return n, size


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a reader sees the old file or the whole new one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def warn_corrupt(path: Path, reason: str) -> None:
    """The one-line warning for an entry that is rebuilt instead of trusted."""
    warnings.warn(f"paretogait cache: ignoring {path.name} ({reason}); rebuilding it", CacheWarning,
                  stacklevel=3)


def is_stale_lock(path: Path, max_age_s: float = 900.0) -> bool:
    try:
        return time.time() - path.stat().st_mtime > max_age_s
    except FileNotFoundError:
        return True
