"""paretogait: which optimality criteria make a predicted gait match human data.

A study (a TOML file) names a model, objectives, a scalarisation, a
lower-level solver, an upper-level search over the objective weights and,
optionally, reference data; :class:`Study` runs it and stores every
evaluation in one HDF5 file.

Example
-------
>>> import paretogait
>>> study = paretogait.Study.from_file("studies/quickstart.toml", out="/tmp/quick.h5")  # doctest: +SKIP
>>> summary = study.run()  # doctest: +SKIP

Heavy back ends (CasADi, MuJoCo, pymoo) are imported by the plugins that need
them, so ``import paretogait`` stays fast.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = [
    "ParetogaitError",
    "Study",
    "StudySummary",
    "__version__",
    "load_study_file",
    "open_study",
    "parse_study",
    "registry",
]

from paretogait import registry
from paretogait.errors import ParetogaitError

if TYPE_CHECKING:  # pragma: no cover
    from paretogait.config import load_study_file, parse_study
    from paretogait.runner import Study, StudySummary
    from paretogait.storage import open_study


def __getattr__(name: str) -> Any:
    if name in ("Study", "StudySummary"):
        from paretogait import runner

        return getattr(runner, name)
    if name in ("load_study_file", "parse_study"):
        from paretogait import config

        return getattr(config, name)
    if name == "open_study":
        from paretogait.storage import open_study

        return open_study
    raise AttributeError(f"module 'paretogait' has no attribute {name!r}")
