"""``non_dominated`` against an independent brute-force implementation."""

from __future__ import annotations

import numpy as np
import pytest

from paretogait.pareto import non_dominated


def brute_force(F: np.ndarray) -> np.ndarray:
    """O(n^2) reference: row i is kept when it is finite and no finite row dominates it."""
    F = np.asarray(F, dtype=float)
    finite = [i for i in range(len(F)) if np.all(np.isfinite(F[i]))]
    keep = []
    for i in finite:
        dominated = any(
            np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in finite if j != i
        )
        if not dominated:
            keep.append(i)
    return np.array(keep, dtype=int)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("n_obj", [2, 3, 4])
def test_matches_brute_force_on_random_data(seed: int, n_obj: int) -> None:
    rng = np.random.default_rng(1000 * n_obj + seed)
    n = int(rng.integers(2, 60))
    # integers on a coarse grid: many ties and exact duplicates
    F = rng.integers(0, 6, size=(n, n_obj)).astype(float)
    # some rows with NaN / inf, never on the front
    bad = rng.random(n) < 0.15
    cols = rng.integers(0, n_obj, size=n)
    F[bad, cols[bad]] = np.where(rng.random(bad.sum()) < 0.5, np.nan, np.inf)
    # exact duplicates of some rows
    dup = rng.integers(0, n, size=5)
    F = np.vstack([F, F[dup]])
    got = non_dominated(F)
    np.testing.assert_array_equal(got, brute_force(F))
    assert got.dtype.kind == "i"
    assert np.all(np.diff(got) > 0), "indices must be sorted"


@pytest.mark.parametrize("seed", range(5))
def test_matches_brute_force_on_continuous_fronts(seed: int) -> None:
    rng = np.random.default_rng(seed)
    # points near a convex front plus dominated noise
    t = rng.random(40)
    front = np.column_stack([t, (1 - np.sqrt(t)) ** 2])
    F = np.vstack([front, front + rng.random((40, 2)) * 0.3])
    np.testing.assert_array_equal(non_dominated(F), brute_force(F))


def test_nan_rows_are_excluded() -> None:
    F = np.array([[0.0, 0.0], [np.nan, -1.0], [1.0, 1.0], [-1.0, np.nan]])
    # without the NaN rows, row 0 dominates row 2; NaN rows are never on the front
    np.testing.assert_array_equal(non_dominated(F), [0])


def test_nan_row_does_not_dominate() -> None:
    # -inf in the NaN row would dominate everything if non-finite rows took part
    F = np.array([[1.0, 1.0], [-np.inf, np.nan], [2.0, 0.5]])
    np.testing.assert_array_equal(non_dominated(F), [0, 2])


def test_duplicates_are_all_kept() -> None:
    F = np.array([[1.0, 2.0], [2.0, 1.0], [1.0, 2.0], [3.0, 3.0], [2.0, 1.0]])
    np.testing.assert_array_equal(non_dominated(F), [0, 1, 2, 4])


def test_weakly_dominated_row_is_excluded() -> None:
    # equal in one objective, worse in the other
    F = np.array([[1.0, 1.0], [1.0, 2.0]])
    np.testing.assert_array_equal(non_dominated(F), [0])


def test_edge_cases() -> None:
    assert non_dominated(np.zeros((0, 2))).size == 0
    assert non_dominated(np.full((3, 2), np.nan)).size == 0
    np.testing.assert_array_equal(non_dominated(np.array([[np.nan, 1.0], [5.0, 5.0]])), [1])
    np.testing.assert_array_equal(non_dominated(np.array([[3.0, 1.0]])), [0])
    # a single objective: every minimal value, duplicates kept
    np.testing.assert_array_equal(non_dominated(np.array([[2.0], [1.0], [1.0], [3.0]])), [1, 2])
