"""`calib verify RUN`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..console import print_table, stage_command
from .args import cell_option, run_argument


@stage_command
def command(
    run: Optional[Path] = run_argument("Run folder with identified.yaml and measurements/verification.csv."),
    cell: Optional[Path] = cell_option(),
    plot: bool = typer.Option(True, help="Write report/verification.png."),
    reregister: bool = typer.Option(False, help="Re-register the tracker -> base transform on the verification "
                                    "set (when the tracker moved since calibration)."),
) -> None:
    """Errors of the nominal and the calibrated model on separate verification poses."""
    from stages.model import ensure_model
    from stages.verify import run_verify

    run = ensure_model(run, cell)

    res = run_verify(run, plot=plot, reregister=reregister)
    d = res.doc
    rows = [[k, f"{1e3 * d['nominal'][k]:.4f}", f"{1e3 * d['calibrated'][k]:.4f}"] for k in ("mean", "rms", "median", "max")]
    print_table(f"{res.path}: {d['poses']} poses, {d['readings']} marker readings (errors in mm)",
                ["error", "nominal", "calibrated"], rows)
    typer.echo(f"improvement: {d['improvement_percent']:.1f} % (1 - calibrated / nominal mean error, "
               "the rate of Table I in Pascal et al.'s ROS calibration paper)")
    if res.plot:
        typer.echo(f"plot: {res.plot}")
    from stages.report import run_report  # the run's report page, now with the verification

    typer.echo(f"report: {run_report(run, plots=plot).path}")
