"""The run folder: artifact names, and the context every stage after `model` starts from."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .artifacts import check_header, check_schema, input_path, read_yaml
from .artifacts.model import Model
from .cell import Cell, load_cell
from .errors import CalibError
from .kinematics import KinematicModel, build_model
from .textfiles import read_text
from .urdf import Urdf, parse_urdf

# Every file of a run folder, named here only (stages, the report, the Makefile's documentation
# and docs/artifacts.md take them from this module).
MODEL = "model.yaml"
ROBOT_URDF = "robot.urdf"  # the URDF `calib model` writes for a cell given as a DH table
SAMPLES = "samples.csv"
SELECTION = "selection.csv"
MEASUREMENTS = "measurements"
IDENTIFIED = "identified.yaml"
VERIFICATION = "verification.yaml"
CALIBRATED_URDF = "calibrated.urdf"
EXPORTS = {  # calib export-urdf --format F -> the file it writes in RUN/ (unless --out)
    "urdf": CALIBRATED_URDF,
    "ur": "ur_kinematics.yaml",
    "franka": "franka_kinematics.yaml",
    "xacro": "calibration.xacro",
    "ros2_control": "ros2_control_offsets.xacro",
    "tf": "tracker_tf.yaml",
}
CORRECTIONS = "corrections.yaml"
PREDICTIONS = "predictions.csv"
REPORT = "report"
REPORT_INDEX = "index.html"  # in REPORT/
TRUTH = "sim_truth.yaml"  # written by the simulated driver; identify never reads it
LOCK = ".calib.lock"  # held by the stage writing the run (calibcli/runlock.py)
SETS = ("calibration", "verification")
SELECTIONS = {"calibration": SELECTION, "verification": "selection-verification.csv"}
SELECTION_ADD = "selection-add.csv"  # calib select --add: the next poses that most shrink the uncertainty
# figures in REPORT/ (PNG files next to the page)
SAMPLES_FIGURE = "samples.png"  # calib sample
VERIFICATION_FIGURE = "verification.png"  # calib verify and the report
MARKER_ERRORS_FIGURE = "errors-per-marker.png"
HISTOGRAM_FIGURE = "error-histogram.png"
RESIDUALS_FIGURE = "residuals.png"
UNCERTAINTY_FIGURE = "uncertainty.png"  # the report's workspace map of the predicted uncertainty
FIXED_POINTS_FIGURE = "fixed-points-{}.png"  # one per tool position: consistency before/after (calib verify)
FIGURES = {  # file -> what it shows
    SAMPLES_FIGURE: "the sampled configurations",
    VERIFICATION_FIGURE: "error per verification pose",
    MARKER_ERRORS_FIGURE: "error per marker and pose",
    HISTOGRAM_FIGURE: "histogram of the verification errors",
    RESIDUALS_FIGURE: "calibration residuals per marker",
    UNCERTAINTY_FIGURE: "predicted tool position uncertainty over the workspace",
}


def _check_set(set_name: str) -> None:
    if set_name not in SETS:
        raise CalibError(f"unknown measurement set '{set_name}'; use one of {', '.join(SETS)}", None, "--set")


def selection_path(run: Path, set_name: str) -> Path:
    """RUN/selection.csv (calibration) or RUN/selection-verification.csv."""
    _check_set(set_name)
    return run / SELECTIONS[set_name]


def measurement_path(run: Path, set_name: str) -> Path:
    """RUN/measurements/<set>.csv."""
    _check_set(set_name)
    return run / MEASUREMENTS / f"{set_name}.csv"


def bridge_log_path(run: Path, set_name: str) -> Path:
    """RUN/measurements/<set>.bridge.log: the stderr of the exec driver's bridge process."""
    return run / MEASUREMENTS / f"{set_name}.bridge.log"


def fixed_points_figure(group: str) -> str:
    """The figure of one tool position (or the cell's own fixed points) of `calib verify`."""
    return FIXED_POINTS_FIGURE.format("".join(c if c.isalnum() or c in "-_." else "_" for c in group))


def report_path(run: Path, name: str = REPORT_INDEX) -> Path:
    """RUN/report/<name>: the report page, one of FIGURES, or a tool position's figure."""
    prefix, _, suffix = FIXED_POINTS_FIGURE.partition("{}")
    if name != REPORT_INDEX and name not in FIGURES and not (name.startswith(prefix) and name.endswith(suffix)):
        raise ValueError(f"{name} is not a report file; add it to calibcli.run.FIGURES")
    return run / REPORT / name


# The artifacts of a run (path relative to RUN, schema, the stage that writes it), in pipeline order.
ARTIFACTS: tuple[tuple[str, str, str], ...] = (
    (MODEL, "calib/model", "model"),
    (SAMPLES, "calib/samples", "sample"),
    *((SELECTIONS[s], "calib/selection", "select") for s in SETS),
    (SELECTION_ADD, "calib/selection", "select"),
    *((f"{MEASUREMENTS}/{s}.csv", "calib/measurements", "measure") for s in SETS),
    (IDENTIFIED, "calib/identified", "identify"),
    (VERIFICATION, "calib/verification", "verify"),
    (CORRECTIONS, "calib/corrections", "export-urdf"),
    (PREDICTIONS, "calib/predictions", "predict"),
    (TRUTH, "calib/truth", "measure"),
)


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
    rerun = Model.remake(run)
    doc = read_yaml(path, Model.SCHEMA, rerun=rerun, check_inputs=False)
    check_schema(path, doc, Model.SCHEMA, rerun)
    Model.from_doc(doc, path)  # validated: a one-line error naming the field
    try:
        cell_path = input_path(path, doc, "cell")
    except (KeyError, TypeError):
        raise CalibError(f"is not a model artifact; rerun `calib model {run} --cell CELL.yaml`", path) from None
    check_header(path, doc, Model.SCHEMA, rerun=f"calib model {run} --cell {os.path.relpath(cell_path)}")
    cell = load_cell(cell_path)
    urdf_path = input_path(path, doc, "urdf")
    urdf = parse_urdf(read_text(urdf_path, "URDF"), str(urdf_path))
    model = cell_model(cell, urdf)
    names = [p["name"] for p in doc["parameters"]]
    if names != [p.name for p in model.parameters]:
        raise CalibError(f"parameters differ from what this calib builds; rerun `calib model {run}`", path)
    ident = tuple(i for i, p in enumerate(doc["parameters"]) if p.get("identifiable"))
    return RunContext(run, doc, cell, urdf, model, ident)
