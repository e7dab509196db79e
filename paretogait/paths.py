"""Where the project's data live.

paretogait is installed from its source tree (``pip install -e .``); the
model parameter files and project-made data sit in ``data/`` beside the
package.  ``PARETOGAIT_DATA`` overrides that folder, and
``PARETOGAIT_SHARED_DATA`` names the folder of published reference data
(by default ``../shared/data`` beside the checkout).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["data_dir", "models_dir", "project_root", "shared_data_dir"]


def project_root() -> Path:
    return Path(__file__).resolve().parents[1]


def data_dir() -> Path:
    env = os.environ.get("PARETOGAIT_DATA")
    return Path(env) if env else project_root() / "data"


def models_dir() -> Path:
    return data_dir() / "models"


def shared_data_dir() -> Path:
    env = os.environ.get("PARETOGAIT_SHARED_DATA")
    return Path(env) if env else project_root().parent / "shared" / "data"
