"""`calib export-urdf RUN`."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..console import print_table, stage_command
from .args import cell_option, run_argument


@stage_command
def command(
    run: Optional[Path] = run_argument("Run folder with identified.yaml."),
    cell: Optional[Path] = cell_option(),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Where to write the URDF (default RUN/calibrated.urdf)."),
    tracker_root: bool = typer.Option(True, "--tracker-root/--robot-root", help="Root the URDF at the tracker "
                                      "(predictions in the tracker frame), or keep the robot's own root with "
                                      "the tracker as a child link (for simulators and MoveIt)."),
) -> None:
    """Write the calibrated URDF (any URDF consumer loads it) and corrections.yaml."""
    from stages.export_urdf import run_export
    from stages.model import ensure_model

    run = ensure_model(run, cell)

    res = run_export(run, out, tracker_root)
    rows = []
    for j in res.doc["joints"]:
        d = j["delta"]
        t = 1e3 * (d["tx"] ** 2 + d["ty"] ** 2 + d["tz"] ** 2) ** 0.5
        r = 1e3 * (d["rx"] ** 2 + d["ry"] ** 2 + d["rz"] ** 2) ** 0.5
        off = f"{1e3 * j['offset']:.3f}" if "offset" in j else ""
        rows.append([j["joint"], f"{t:.3f}", f"{r:.3f}", off])
    print_table(f"{res.urdf}  (+ {res.corrections})", ["joint", "|dt| (mm)", "|dr| (mrad)", "offset (mrad or mm)"], rows)
