"""Study files: strict TOML schemas, nested like the objects they build.

A study file has the sections ``[study]``, ``[model]``, ``[[objectives]]``,
``[scalarization]``, ``[solver]``, ``[search]``, ``[reference]``,
``[normalization]``, ``[executor]`` and ``[storage]`` (see
``docs/study_files.md``).  Plugin sections hold ``name`` plus that plugin's
own settings, which are checked against the plugin constructor's signature:
an unknown key or a value of the wrong type is an error that names the key
path and the allowed keys or values.

Example
-------
>>> from paretogait.config import parse_study
>>> spec = parse_study('''
... [model]
... name = "toy_point"
... [[objectives]]
... name = "toy_distance"
... anchor = [0.0, 0.0]
... [[objectives]]
... name = "toy_distance"
... anchor = [1.0, 0.0]
... [solver]
... name = "toy_analytic"
... [search]
... name = "lattice"
... divisions = 4
... ''')
>>> spec.search.name, spec.search.params
('lattice', {'divisions': 4})
"""

from __future__ import annotations

import inspect
import os
import tomllib
import typing
from pathlib import Path
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    create_model,
    model_validator,
)

from paretogait.errors import ConfigError

__all__ = [
    "PluginSpec",
    "MetricSpec",
    "StudySpec",
    "parse_study",
    "load_study_file",
    "validate_plugin_params",
    "expand_path",
]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class PluginSpec(BaseModel):
    """``name`` plus the plugin's own settings (validated against its signature)."""

    model_config = ConfigDict(extra="allow", strict=True, frozen=True)
    name: str

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.__pydantic_extra__ or {})


class MetricSpec(PluginSpec):
    """A deviation term: a metric plugin plus the column ``label`` it is stored under."""

    label: str = ""

    @property
    def params(self) -> dict[str, Any]:
        return dict(self.__pydantic_extra__ or {})


class StudySection(_Strict):
    name: str = "study"
    description: str = ""
    seed: int = Field(default=0, ge=0)
    #: Warm-start every search solve from the nearest evaluated weights (false: cold solves).
    warm_start: bool = True


class ReferenceSection(_Strict):
    #: Tidy CSV or OpenSim .sto/.mot file; relative paths are relative to the study file.
    path: str
    metrics: list[MetricSpec] = Field(default_factory=list)
    #: Fitness given to a failed evaluation (documented in docs/study_files.md).
    penalty: float = Field(default=1.0e3, gt=0)

    @model_validator(mode="after")
    def _labels(self) -> ReferenceSection:
        labels = [m.label or m.name for m in self.metrics]
        dup = {x for x in labels if labels.count(x) > 1}
        if dup:
            raise ValueError(f"metric labels must be unique; repeated: {sorted(dup)}")
        return self


class NormalizationSection(_Strict):
    kind: Literal["anchors", "none", "fixed"] = "anchors"
    utopia: list[float] | None = None
    nadir: list[float] | None = None
    #: kind = "anchors": take the anchors of this earlier study file (same problem).
    anchors_from: str | None = None
    #: kind = "anchors": reuse and fill the user anchor cache (see paretogait.anchors).
    cache: bool = True

    @model_validator(mode="after")
    def _fixed(self) -> NormalizationSection:
        if self.kind == "fixed" and (self.utopia is None or self.nadir is None):
            raise ValueError("kind = 'fixed' needs both 'utopia' and 'nadir'")
        if self.kind != "fixed" and (self.utopia is not None or self.nadir is not None):
            raise ValueError("'utopia' and 'nadir' are only allowed with kind = 'fixed'")
        if self.kind != "anchors" and self.anchors_from is not None:
            raise ValueError("'anchors_from' is only allowed with kind = 'anchors'")
        return self


class ExecutorSection(_Strict):
    kind: Literal["process", "thread", "serial", "dask"] = "process"
    workers: int | None = Field(default=None, ge=1)
    #: Dask scheduler address (``tcp://host:8786``); required for kind = "dask".
    address: str | None = None
    #: Seconds to wait for the Dask scheduler before giving up.
    connect_timeout: float = Field(default=10.0, gt=0)

    @model_validator(mode="after")
    def _dask(self) -> ExecutorSection:
        if self.kind == "dask" and not self.address:
            raise ValueError("kind = 'dask' needs 'address' (the scheduler, e.g. tcp://host:8786)")
        return self


class StorageSection(_Strict):
    path: str | None = None
    trajectories: bool = True


class StudySpec(_Strict):
    study: StudySection = Field(default_factory=StudySection)
    model: PluginSpec
    objectives: list[PluginSpec] = Field(min_length=1)
    scalarization: PluginSpec = Field(default_factory=lambda: PluginSpec(name="chebyshev"))
    solver: PluginSpec
    search: PluginSpec
    reference: ReferenceSection | None = None
    normalization: NormalizationSection = Field(default_factory=NormalizationSection)
    executor: ExecutorSection = Field(default_factory=ExecutorSection)
    storage: StorageSection = Field(default_factory=StorageSection)

    #: Folder relative paths are resolved against (the study file's folder).
    base_dir: str = "."
    #: The study file's text, stored verbatim in the HDF5 file.
    source_text: str = ""
    #: Where the text came from (the path as given), the prefix of build errors.
    _source: str = PrivateAttr(default="<study>")

    @property
    def source(self) -> str:
        """The study file's path as given (``"<study>"`` for text parsed without one)."""
        return self._source

    def resolve(self, path: str) -> Path:
        return expand_path(path, Path(self.base_dir))

    def with_solver_settings(self, **settings: Any) -> StudySpec:
        """A copy whose ``[solver]`` settings are updated with ``settings`` (the solver's name kept)."""
        params = {**self.solver.params, **settings}
        return self.model_copy(update={"solver": PluginSpec(name=self.solver.name, **params)})


def expand_path(path: str, base: Path) -> Path:
    """``{shared_data}`` and ``{data}`` expand to the data folders; relative to ``base``."""
    from paretogait import paths

    text = path.replace("{shared_data}", str(paths.shared_data_dir())).replace(
        "{data}", str(paths.data_dir())
    )
    p = Path(os.path.expanduser(text))
    return p if p.is_absolute() else (base / p)


def _loc(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _describe(err: dict[str, Any], model: type[BaseModel] | None = None) -> str:
    loc = _loc(tuple(p for p in err["loc"] if not str(p).startswith("function-")))
    kind = err["type"]
    if kind == "extra_forbidden":
        allowed = _allowed_keys(model, err["loc"]) if model else []
        hint = f"; allowed keys: {', '.join(allowed)}" if allowed else ""
        return f"{loc}: unknown key{hint}"
    if kind == "missing":
        return f"{loc}: required key is missing"
    msg = err["msg"]
    if "input" in err and kind not in ("model_type", "dict_type"):
        return f"{loc}: {msg}; got {err['input']!r}"
    return f"{loc}: {msg}"


def _allowed_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    current: Any = model
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        field = getattr(current, "model_fields", {}).get(part)
        if field is None:
            return []
        ann = field.annotation
        for cand in (ann, *typing.get_args(ann)):
            if isinstance(cand, type) and issubclass(cand, BaseModel):
                current = cand
                break
            for sub in typing.get_args(cand):
                if isinstance(sub, type) and issubclass(sub, BaseModel):
                    current = sub
                    break
    fields = getattr(current, "model_fields", {})
    return [k for k in fields if k not in ("base_dir", "source_text")]


def _raise_validation(exc: ValidationError, source: str, model: type[BaseModel] | None) -> None:
    errors = exc.errors()
    first = _describe(errors[0], model)
    more = f" (and {len(errors) - 1} more error(s))" if len(errors) > 1 else ""
    raise ConfigError(f"{source}: {first}{more}") from None


def parse_study(text: str, *, source: str = "<study>", base_dir: str | Path = ".") -> StudySpec:
    """Parse and validate study-file text (sections only; plugin settings are
    validated when the study is built, against each plugin's signature)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source} is not valid TOML: {exc}") from None
    for reserved in ("base_dir", "source_text"):
        if reserved in data:
            raise ConfigError(f"{source}: {reserved}: unknown key")
    try:
        spec = StudySpec.model_validate(
            {**data, "base_dir": str(base_dir), "source_text": text}
        )
    except ValidationError as exc:
        _raise_validation(exc, source, StudySpec)
        raise  # unreachable
    spec._source = source
    return spec


def load_study_file(path: str | Path) -> StudySpec:
    """Read and validate a study file from disk."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"study file not found: {p}")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{p} is not valid TOML: it is not UTF-8 text") from None
    return parse_study(text, source=str(p), base_dir=p.resolve().parent)


def validate_plugin_params(cls: type, params: dict[str, Any], *, where: str) -> dict[str, Any]:
    """Check ``params`` against ``cls.__init__``'s signature and annotations.

    Returns the validated settings (with defaults left to the constructor).
    """
    sig = inspect.signature(cls.__init__)
    try:
        hints = typing.get_type_hints(cls.__init__)
    except Exception:  # unresolvable annotations: fall back to Any
        hints = {}
    fields: dict[str, Any] = {}
    for p in sig.parameters.values():
        if p.name == "self":
            continue
        ann = hints.get(p.name, Any)
        default = ... if p.default is inspect.Parameter.empty else p.default
        fields[p.name] = (ann, default)
    name = getattr(cls, "plugin_name", "") or cls.__name__
    model = create_model(
        f"Params_{cls.__name__}",
        __config__=ConfigDict(extra="forbid", strict=True, arbitrary_types_allowed=True),
        **fields,
    )
    try:
        validated = model.model_validate(params)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        more = f" (and {len(exc.errors()) - 1} more error(s))" if len(exc.errors()) > 1 else ""
        if err["type"] == "extra_forbidden":
            allowed = ", ".join(fields) or "(none)"
            raise ConfigError(
                f"{where}.{loc}: unknown setting of plugin {name!r}; allowed: {allowed}{more}"
            ) from None
        if err["type"] == "missing":
            raise ConfigError(f"{where}.{loc}: required setting of plugin {name!r} is missing") from None
        raise ConfigError(
            f"{where}.{loc}: {err['msg']}; got {err.get('input')!r}{more}"
        ) from None
    return {k: getattr(validated, k) for k in params}
