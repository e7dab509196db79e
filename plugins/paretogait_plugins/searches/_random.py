"""A search's own stream of NumPy's global random state.

``cma`` and ``pymoo`` draw from ``np.random``'s global state.  A search that
must replay deterministically (given its seed and the told values) keeps its
own copy of that state and swaps it in only while the library draws, so that
nothing else in the process moves the search's stream and the search moves
no one else's.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

__all__ = ["GlobalRandomStream"]


class GlobalRandomStream:
    """``np.random``'s global state, kept apart: the process's own state outside :meth:`active`.

    ``seed``: seed the stream (``np.random.seed``); ``None`` starts it from the
    current global state (for a library that seeds it itself, as ``cma`` does
    when it is built inside :meth:`active`).
    """

    def __init__(self, seed: int | None = None) -> None:
        saved = np.random.get_state()
        if seed is not None:
            np.random.seed(int(seed) % (2**32))
        self.state: Any = np.random.get_state()
        np.random.set_state(saved)

    @contextmanager
    def active(self) -> Iterator[None]:
        """Draw from this stream inside the block; the process's state is restored after it."""
        saved = np.random.get_state()
        np.random.set_state(self.state)
        try:
            yield
        finally:
            self.state = np.random.get_state()
            np.random.set_state(saved)
