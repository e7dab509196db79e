"""``paretogait plugins ...``: what is registered, and what failed to load."""

from __future__ import annotations

import typer

from paretogait.interfaces import FAMILIES

app = typer.Typer(help="Inspect registered plugins.", no_args_is_help=True)


@app.command("list")
def list_plugins(
    family: str = typer.Option(None, "--family", "-f",
                               help=f"Only this family ({', '.join(FAMILIES)})."),
) -> None:
    """List every plugin of every family, with its distribution and load status."""
    import warnings

    from rich.console import Console
    from rich.table import Table

    from paretogait import registry
    from paretogait.cli.app import user_errors

    with user_errors():
        families = [family] if family else list(FAMILIES)
        for fam in families:
            registry.entries(fam)  # validates the family name
    table = Table(title="paretogait plugins")
    for col in ("family", "name", "distribution", "version", "status"):
        table.add_column(col)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for fam in families:
            entries = registry.entries(fam)
            if not entries:
                table.add_row(fam, "-", "-", "-", "(none registered)")
            for e in entries.values():
                status = "ok" if e.ok else f"[red]error: {e.error}[/red]"
                table.add_row(fam, e.name, e.distribution, e.version, status)
    Console(width=160).print(table)
