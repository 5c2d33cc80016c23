"""`calib predict`: where the calibrated robot really puts its markers and tool, per joint row.

Each position comes with its 95 % bound (<marker>_u95, tool_u95 [m]): the radius within which
the true position lies with 95 % probability given the identified parameters' covariance.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calibcli.artifacts import write_csv
from calibcli.calibrated import load_calibrated, visiting_directions
from calibcli.errors import CalibError
from calibcli.outputs import check_output
from calibcli.reading_checks import check_joint_values
from calibcli.run import IDENTIFIED, MODEL, PREDICTIONS, load_context
from calibcli.runlock import writes_run


@dataclass(frozen=True)
class PredictResult:
    path: Path
    rows: int


def _quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix, w >= 0."""
    import scipy.spatial.transform as st

    x, y, z, w = st.Rotation.from_matrix(R).as_quat()
    q = np.array([w, x, y, z])
    return q if w >= 0 else -q


@writes_run("predict")
def run_predict(run: Path, joints_file: Path, out: Path | None = None) -> PredictResult:
    """Predict marker positions and tool poses (tracker frame) for each row of a joint CSV."""
    import pandas as pd

    ctx = load_context(run)
    robot = load_calibrated(ctx)
    if not joints_file.is_file():
        raise CalibError("joint file not found", joints_file)
    try:
        frame = pd.read_csv(joints_file, comment="#")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise CalibError(f"cannot be read as CSV ({str(exc).strip().splitlines()[-1]})", joints_file) from None
    if len(frame) == 0:
        raise CalibError("holds no joint rows", joints_file)
    names = list(ctx.model.joint_names)
    cols = []
    for j in names:
        col = next((c for c in (f"q_{j}", j) if c in frame.columns), None)
        if col is None:
            raise CalibError(f"no column q_{j} (or {j}); one column per joint, radians or metres", joints_file)
        cols.append(col)
    Q = frame[cols].apply(pd.to_numeric, errors="coerce").to_numpy(float)
    if not np.all(np.isfinite(Q)):
        i, k = np.argwhere(~np.isfinite(Q))[0]
        raise CalibError(f"'{frame[cols[k]].iloc[i]}' is not a number", joints_file, f"row {i + 2}, column {cols[k]}")
    rows = [str(i + 2) for i in range(len(Q))]
    check_joint_values(Q, ctx, joints_file, rows, cols)
    D = visiting_directions(Q)  # rows in visiting order give the approach side of every joint
    P, T = robot.predict(Q, D)
    U, U_tool = robot.bounds(Q, D)
    out_frame = pd.DataFrame({"pose": frame["pose"].astype(str) if "pose" in frame.columns else
                              [f"p{i + 1:04d}" for i in range(len(Q))]})
    for j, m in enumerate(ctx.model.marker_names):
        for c, axis in enumerate("xyz"):
            out_frame[f"{m}_{axis}"] = P[:, j, c]
    for c, axis in enumerate("xyz"):
        out_frame[f"tool_{axis}"] = T[:, c, 3]
    quats = np.array([_quaternion(t[:3, :3]) for t in T]) if len(T) else np.zeros((0, 4))
    for c, name in enumerate(("qw", "qx", "qy", "qz")):
        out_frame[f"tool_{name}"] = quats[:, c]
    for j, m in enumerate(ctx.model.marker_names):
        out_frame[f"{m}_u95"] = U[:, j]
    out_frame["tool_u95"] = U_tool
    path = check_output(out, run, run / PREDICTIONS) if out else run / PREDICTIONS
    write_csv(path, "calib/predictions", out_frame,
              {"model": run / MODEL, "identified": run / IDENTIFIED, "joints": joints_file},
              {"frame": ctx.cell.base_link if ctx.doc["identifiability"].get("base") else "tracker",  # tracker-free
               "tool_link": ctx.cell.tool_link,
               "u95": "95 % bound [m] of each predicted position from the identified parameters' covariance"})
    return PredictResult(path, len(Q))
