"""Exceptions of paretogait.

Every error a user can cause by bad input derives from :class:`ParetogaitError`;
the CLI turns it into a one-line message and exit code 2.  Anything else is a
bug and keeps its traceback.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "InputError",
    "ParetogaitError",
    "PluginError",
    "PluginNotFoundError",
    "ReferenceError_",
    "SchemaVersionError",
    "StoreError",
]


class ParetogaitError(Exception):
    """Base class of every error caused by user input (exit code 2 in the CLI)."""


class ConfigError(ParetogaitError):
    """A study file is not valid TOML or does not match the schema."""


class PluginError(ParetogaitError):
    """A plugin cannot be found, loaded or constructed."""


class PluginNotFoundError(PluginError, LookupError):
    """No plugin of that name is registered in the family."""


class StoreError(ParetogaitError):
    """An HDF5 file is not a paretogait study or cannot be written."""


class SchemaVersionError(StoreError):
    """An HDF5 study was written with another storage schema version."""


class ReferenceError_(ParetogaitError):
    """A reference data file is missing or malformed."""


class InputError(ParetogaitError, ValueError):
    """A value passed to the public API is out of its documented domain."""
