"""The ``paretogait`` command line (Typer), a thin layer over the Python API."""
from paretogait.cli.app import app, main

__all__ = ["app", "main"]
