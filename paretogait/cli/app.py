"""The root ``paretogait`` command and the error policy of every command.

Bad input (any :class:`paretogait.errors.ParetogaitError`) prints one line,
``error: <what is wrong>``, on stderr and exits with code 2; no traceback.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

import typer

from paretogait import __version__
from paretogait.errors import ParetogaitError

app = typer.Typer(
    name="paretogait",
    help="Predict gait for objective weights and find the weights that match human data.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn bad input into one line on stderr and exit code 2."""
    try:
        yield
    except ParetogaitError as exc:
        message = " ".join(str(exc).split("\n"))
        typer.echo(f"error: {message}", err=True)
        raise typer.Exit(code=2) from None


def _version(value: bool) -> None:
    if value:
        typer.echo(f"paretogait {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Show the version and exit."),
) -> None:
    """paretogait: multi-objective predictive gait simulation."""


def _register() -> None:
    import warnings
    from importlib.metadata import entry_points

    from paretogait.cli import cache, plugins, study

    app.add_typer(plugins.app, name="plugins")
    app.add_typer(study.app, name="study")
    app.add_typer(cache.app, name="cache")
    # command groups of installed plugin packages (``[project.entry-points."paretogait.cli"]``,
    # e.g. ``reflex``): the core names none of them
    for ep in entry_points(group="paretogait.cli"):
        if ep.name in ("plugins", "study", "cache"):
            continue
        try:
            sub = ep.load()
        except Exception as exc:  # noqa: BLE001 - a broken plugin must not break the CLI
            warnings.warn(f"paretogait CLI group {ep.name!r} failed to load: {exc}", stacklevel=1)
            continue
        app.add_typer(sub, name=ep.name)


_register()


def main() -> None:
    """Console-script entry point."""
    sys.exit(app())
