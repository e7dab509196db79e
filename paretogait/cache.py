"""A per-process cache for what plugins build from a problem (NLPs, MuJoCo models).

Plugin instances travel to worker processes by pickling and drop their lazily
built state on the way (see :class:`paretogait.interfaces.Plugin`).  A worker
that solves many weight vectors of the same study should build its NLP once:
``worker_cache(key, build)`` returns the object built for ``key`` in this
process, building it on first use.  Keys must identify everything the built
object depends on (typically the problem token and the plugin's settings).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

__all__ = ["clear_worker_cache", "worker_cache"]

T = TypeVar("T")
_CACHE: OrderedDict[Hashable, Any] = OrderedDict()
_MAX_ENTRIES = 8


def worker_cache(key: Hashable, build: Callable[[], T]) -> T:
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    value = build()
    _CACHE[key] = value
    while len(_CACHE) > _MAX_ENTRIES:
        _CACHE.popitem(last=False)
    return value


def clear_worker_cache() -> None:
    _CACHE.clear()
