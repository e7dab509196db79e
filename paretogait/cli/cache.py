"""``paretogait cache ...``: the persistent cache folder (compiled NLP derivatives)."""

from __future__ import annotations

import typer

app = typer.Typer(help="Show or clear the persistent cache (paretogait.diskcache).",
                  no_args_is_help=True)


def _mb(n: int) -> str:
    return f"{n / 1024 / 1024:.1f} MB"


@app.command("info")
def info() -> None:
    """Where the cache is, how many entries it holds and their size."""
    from paretogait import diskcache

    folder = diskcache.cache_dir()
    groups = diskcache.entries(folder)
    size = sum(p.stat().st_size for files in groups.values() for p in files if p.exists())
    state = "on" if diskcache.enabled() else "off (PARETOGAIT_CACHE)"
    typer.echo(f"folder   {folder}")
    typer.echo(f"cache    {state}")
    typer.echo(f"entries  {len(groups)} ({_mb(size)}; limit {_mb(diskcache.max_bytes())})")


@app.command("clear")
def clear() -> None:
    """Remove every cache entry (they are rebuilt when next needed)."""
    from paretogait import diskcache

    folder = diskcache.cache_dir()
    n, size = diskcache.clear(folder)
    typer.echo(f"removed {n} files ({_mb(size)}) from {folder}")
