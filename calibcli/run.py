"""The run folder: artifact names, and the context every stage after `model` starts from."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .artifacts import check_header, input_path, read_yaml
from .cell import Cell, load_cell
from .errors import CalibError
from .kinematics import KinematicModel, build_model
from .textfiles import read_text
from .urdf import Urdf, parse_urdf

MODEL = "model.yaml"
SAMPLES = "samples.csv"
SELECTION = "selection.csv"
MEASUREMENTS = "measurements"
IDENTIFIED = "identified.yaml"
VERIFICATION = "verification.yaml"
CALIBRATED_URDF = "calibrated.urdf"
CORRECTIONS = "corrections.yaml"
REPORT = "report"
TRUTH = "sim_truth.yaml"  # written by the simulated driver; identify never reads it
SETS = ("calibration", "verification")


def measurement_path(run: Path, set_name: str) -> Path:
    if set_name not in SETS:
        raise CalibError(f"unknown measurement set '{set_name}'; use one of {', '.join(SETS)}")
    return run / MEASUREMENTS / f"{set_name}.csv"


def default_run(cell_path: Path | None, run: Path | None) -> Path:
    """RUN if given, else runs/<cell name>/ next to the current folder."""
    if run is not None:
        return run
    if cell_path is None:
        raise CalibError("give a run folder, or --cell to use runs/<cell name>/")
    return Path("runs") / load_cell(cell_path).name


def cell_model(cell: Cell, urdf: Urdf) -> KinematicModel:
    """The calibration model a cell describes (errors name cell.yaml's fields)."""
    return build_model(urdf, cell.base_link, cell.tool_link, list(cell.markers), cell.joints, cell.ranges,
                       cell=cell.path)


@dataclass(frozen=True)
class RunContext:
    """What `calib model` fixed for a run: the cell, the robot and the calibration model."""

    run: Path
    doc: dict  # model.yaml
    cell: Cell
    urdf: Urdf
    model: KinematicModel
    identifiable: tuple[int, ...]

    @property
    def model_path(self) -> Path:
        return self.run / MODEL

    def nominal_markers(self) -> np.ndarray:
        """Marker points from the cell, NaN rows for markers given as unknown."""
        return np.array([np.full(3, np.nan) if self.cell.markers[m] is None else self.cell.markers[m]
                         for m in self.model.marker_names])


def load_context(run: str | Path) -> RunContext:
    """Read RUN/model.yaml, refuse it when cell or URDF changed, rebuild the model."""
    run = Path(run)
    path = run / MODEL
    doc = read_yaml(path, "calib/model", rerun=f"calib model {run} --cell CELL.yaml", check_inputs=False)
    try:
        cell_path = input_path(path, doc, "cell")
    except (KeyError, TypeError):
        raise CalibError(f"is not a model artifact; rerun `calib model {run} --cell CELL.yaml`", path) from None
    check_header(path, doc, "calib/model", rerun=f"calib model {run} --cell {os.path.relpath(cell_path)}")
    cell = load_cell(cell_path)
    urdf_path = input_path(path, doc, "urdf")
    urdf = parse_urdf(read_text(urdf_path, "URDF"), str(urdf_path))
    model = cell_model(cell, urdf)
    names = [p["name"] for p in doc["parameters"]]
    if names != [p.name for p in model.parameters]:
        raise CalibError(f"parameters differ from what this calib builds; rerun `calib model {run}`", path)
    ident = tuple(i for i, p in enumerate(doc["parameters"]) if p.get("identifiable"))
    return RunContext(run, doc, cell, urdf, model, ident)
