"""The ``fixed`` search: evaluate the weight vectors listed in the study file, once."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from paretogait.interfaces import Search, check_weights


class FixedWeights(Search):
    """Asks for all listed weight vectors in one batch, then stops.

    Example study section::

        [search]
        name = "fixed"
        weights = [[0.25, 0.25, 0.25, 0.25], [0.7, 0.1, 0.1, 0.1]]
    """

    def __init__(self, *, weights: Annotated[list[list[float]],
                                             Field(min_length=1, max_length=100_000)]) -> None:
        self.weights = weights

    @classmethod
    def example_params(cls) -> dict[str, list[list[float]]]:
        return {"weights": [[0.5, 0.3, 0.2], [0.2, 0.3, 0.5]]}

    def _start(self, n_obj: int, seed: int) -> None:
        self.W_ = np.array(
            [check_weights(w, n_obj, what=f"search.weights[{i}]") for i, w in enumerate(self.weights)]
        )
        self.asked_ = False

    def _ask(self) -> np.ndarray:
        if self.asked_:
            return np.zeros((0, self.n_obj_))
        self.asked_ = True
        return self.W_
