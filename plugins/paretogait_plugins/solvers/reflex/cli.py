"""``paretogait reflex ...``: the reflex solver's tools as Typer subcommands.

Registered through the ``paretogait.cli`` entry-point group (the core CLI
adds every command group found there, so it imports no built-in plugin).

* ``paretogait reflex train STUDY --out FILE``: optimise and store a design (:mod:`.train`);
* ``paretogait reflex reference STUDY --out FILE``: a gait reference from a collocation study
  (:mod:`.reference`).

Bad input is one line on stderr, exit code 2.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated

import typer

__all__ = ["app", "invoke"]

app = typer.Typer(name="reflex", help="Reflex-controller tools: train a design, make a gait reference.",
                  no_args_is_help=True, add_completion=False, pretty_exceptions_enable=False)


Opt = typer.Option


@app.command("train")
def train(
    study: Annotated[Path, typer.Argument(help="a study file that uses the reflex solver")],
    out: Annotated[Path, Opt("--out", help="design file (JSON) to write")],
    initial: Annotated[str | None, Opt(help="design file to start from (default: the controller defaults)")] = None,
    generations: Annotated[int, Opt(help="CMA-ES generations")] = 600,
    workers: Annotated[int, Opt(help="simulation processes (default: the CPU count)")] = 0,
    seed: Annotated[int, Opt(help="CMA-ES seed (and the study search's)")] = 0,
    sigma0: Annotated[float | None, Opt(help="initial step size (default: the study's sigma0 x 2)")] = None,
    checkpoint: Annotated[Path | None, Opt(help="resume from / save to this checkpoint")] = None,
    until_criterion: Annotated[bool, Opt(help="stop when the best design meets the walking criterion")] = False,
    elitist: Annotated[bool, Opt(help="keep the best design in the population (CMA_elitist)")] = False,
    popsize: Annotated[int | None, Opt(help="default: the study's solver popsize")] = None,
    set_: Annotated[list[str] | None, Opt("--set", metavar="KEY=VALUE", help=(
        "override a reflex solver setting of the study (a number), e.g. limit_penalty=1; repeatable"))] = None,
    speed: Annotated[float | None, Opt(help="target speed instead of the study's (a curriculum stage)")] = None,
    reference: Annotated[str | None, Opt(help=(
        "gait reference file: start from its heel-strike state (default: the --initial design's "
        "base state, else the mid-stride posture)"))] = None,
    track_weight: Annotated[float, Opt(help="weight of the tracking term (RMS rad from the --reference "
                                           "cycle); 0: off")] = 0.0,
) -> None:
    """Optimise a reflex design for a study's first weight vector and store it with its provenance."""
    from .train import run

    args = SimpleNamespace(
        study=study, out=out, initial=initial, generations=generations, workers=workers or os.cpu_count() or 1,
        seed=seed, sigma0=sigma0, checkpoint=checkpoint, until_criterion=until_criterion, elitist=elitist,
        popsize=popsize, set=list(set_ or []), speed=speed, reference=reference, track_weight=track_weight,
    )
    raise typer.Exit(run(args, _argv("train")))


@app.command("reference")
def reference(
    study: Annotated[Path, typer.Argument(help="a collocation study (e.g. studies/running_collocation.toml)")],
    out: Annotated[Path, Opt("--out", help="gait reference file (JSON) to write")],
    utopia: Annotated[str | None, Opt(help=(
        "fixed normalisation instead of the study's (e.g. when it needs anchor solves): utopia, one "
        "number per objective, comma-separated; with --nadir"))] = None,
    nadir: Annotated[str | None, Opt(help="fixed normalisation nadir, comma-separated")] = None,
) -> None:
    """Solve a collocation study's first weight vector and write its gait reference."""
    from .reference import run

    try:
        vectors = {k: None if v is None else [float(x) for x in v.split(",") if x.strip()]
                   for k, v in (("utopia", utopia), ("nadir", nadir))}
    except ValueError:
        typer.echo("error: --utopia and --nadir take comma-separated numbers, e.g. --utopia 0,0", err=True)
        raise typer.Exit(2) from None
    args = SimpleNamespace(study=study, out=out, **vectors)
    raise typer.Exit(run(args, _argv("reference")))


#: The arguments of the command being run (recorded in the files it writes).
_ARGV: list[str] = []


def _argv(command: str) -> list[str]:
    if _ARGV and _ARGV[0] == command:
        return _ARGV[1:]
    args = sys.argv[1:]
    return args[args.index(command) + 1:] if command in args else args


def invoke(argv: list[str]) -> int:
    """Run ``paretogait reflex ARGV`` in this process and return its exit code (usage errors: 2)."""
    import click

    _ARGV[:] = list(argv)
    try:  # without standalone mode click returns typer.Exit's code instead of exiting
        rc = typer.main.get_command(app).main(args=list(argv), prog_name="paretogait reflex", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return int(exc.exit_code)
    except click.ClickException as exc:  # a usage error: click's one-line message
        exc.show()
        return 2
    finally:
        _ARGV.clear()
    return int(rc or 0)
