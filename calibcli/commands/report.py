"""`calib report RUN`."""

from __future__ import annotations

from pathlib import Path

import typer

from ..console import stage_command


@stage_command
def command(
    run: Path = typer.Argument(..., help="Run folder; every artifact in it is optional."),
    plots: bool = typer.Option(True, help="Draw the figures (report/*.png)."),
) -> None:
    """Write RUN/report/index.html: one page on the whole run (send the report/ folder as is)."""
    from stages.report import run_report

    res = run_report(run, plots=plots)
    for n in res.notes:
        typer.echo(f"note: {n}")
    typer.echo(f"report: {res.path} ({len(res.images)} figures, {res.seconds:.1f} s)")
