"""`calib model RUN --cell CELL.yaml`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..console import print_table, stage_command


@stage_command
def command(
    run: Optional[Path] = typer.Argument(None, help="Run folder (default: runs/<cell name>/)."),
    cell: Path = typer.Option(..., "--cell", "-c", help="The work cell description (cell.yaml)."),
    seed: int = typer.Option(0, help="Seed of the random configurations used for the rank analysis."),
    configurations: int = typer.Option(60, help="Configurations stacked for the rank analysis."),
) -> None:
    """Build the calibration model: parameters, identification Jacobian, identifiable set."""
    from stages.model import run_model

    from ..run import default_run

    run = default_run(cell, run)
    res = run_model(run, cell, seed=seed, configurations=configurations)
    n_geo = sum(p.geometric for p in res.model.parameters)
    print_table(
        f"{res.path}",
        ["parameters", "count"],
        [["joints calibrated", res.model.n_joints], ["geometric parameters", n_geo],
         ["identifiable", len(res.analysis.kept)], ["  base", res.counts.get("base", 0)],
         ["  robot", res.counts.get("robot", 0)], ["  markers", res.counts.get("markers", 0)],
         ["condition number", f"{res.analysis.condition_number:.1f}"]],
    )
