"""Access to the shared reference data from tests."""

from __future__ import annotations

import os
from pathlib import Path

from paretogait import paths

__all__ = ["shared_data_or_skip"]


def shared_data_or_skip() -> Path:
    """The shared reference-data folder; skips the test without it, fails on CI.

    Tests that read published data call this: a developer machine without
    ``../shared/data`` skips them with the reason, while CI (``CI`` set) must
    have the data and fails instead of skipping.
    """
    import pytest

    d = paths.shared_data_dir()
    if not d.is_dir():
        if os.environ.get("CI"):
            pytest.fail(f"shared data folder {d} is missing on CI")
        pytest.skip(f"shared data folder {d} is not present")
    return d
