"""``paretogait study report`` and ``paretogait study compare``; the ``--opensim`` export.

Registered on the ``study`` command group by :func:`register`.
"""

from __future__ import annotations

from pathlib import Path

import typer

from paretogait.cli.app import user_errors


def report(
    study: Path = typer.Argument(..., help="HDF5 study file."),
    out: Path = typer.Option(..., "--out", "-o", help="Folder for report.html, the PNGs and the GIF."),
    eval_id: int = typer.Option(None, "--eval", help="Evaluation to draw (default: the best)."),
    force: bool = typer.Option(False, "--force", help="Overwrite a report already in --out."),
    frames: int = typer.Option(51, "--frames", help="Stick-figure frames over the cycle."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Figures, a stick-figure GIF and one self-contained HTML page of a study."""
    from paretogait.report import build_report

    with user_errors():
        result = build_report(study, out, eval_id=eval_id, force=force,
                              progress=False if quiet else None, instants=frames)
    for note in result.notes[1:]:
        typer.echo(f"note: {note}", err=True)
    typer.echo(f"wrote {result.out / 'report.html'} and {len(result.files) - 1} more files "
               f"(evaluation {result.eval_id})")


def compare(
    studies: list[Path] = typer.Argument(..., help="Two or more HDF5 study files."),
    out: Path = typer.Option(..., "--out", "-o", help="Folder for compare.png and compare.html."),
    force: bool = typer.Option(False, "--force", help="Overwrite a comparison already in --out."),
) -> None:
    """The best predictions of several studies on one set of axes."""
    from paretogait.report import compare_report

    with user_errors():
        result = compare_report(studies, out, force=force)
    for note in result.notes:
        typer.echo(f"note: {note}", err=True)
    typer.echo(f"wrote {result.files['compare.png']} and {result.files['compare.html']}")


def export_opensim(study: Path, out: Path, eval_id: int | None, force: bool) -> None:
    """``study export --opensim DIR`` (called inside the export command's error handling)."""
    from paretogait.opensim_export import export_opensim as run

    files = run(study, out, eval_id=eval_id, force=force)
    typer.echo("wrote " + ", ".join(str(p) for p in files.values()))


def register(app: typer.Typer) -> None:
    app.command("report")(report)
    app.command("compare")(compare)
