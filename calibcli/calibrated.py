"""The identified robot (from identified.yaml): predictions with compliance and backlash included."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .artifacts.identified import Identified
from .errors import CalibError
from .kinematics import KinematicModel
from .run import IDENTIFIED, RunContext


@dataclass(frozen=True)
class CalibratedRobot:
    """A model with its tracker -> base transform and a full parameter vector."""

    ctx: RunContext
    model: KinematicModel  # base placement = identified tracker -> base_link
    theta: np.ndarray
    compliance: bool
    backlash: bool

    def torques(self, Q: np.ndarray) -> np.ndarray | None:
        if not self.compliance:
            return None
        from .simulation import cell_gravity_torques

        return cell_gravity_torques(self.ctx, Q)

    def markers(self, Q: np.ndarray, direction: np.ndarray | None = None) -> np.ndarray:
        """Predicted marker positions in the tracker frame, (N, M, 3)."""
        return self.model.points_at(self.theta, self.tool_frames(Q, direction))

    def tool_frames(self, Q: np.ndarray, direction: np.ndarray | None = None) -> np.ndarray:
        """Predicted tool_link poses in the tracker frame, (N, 4, 4)."""
        d = np.nan_to_num(direction) if (self.backlash and direction is not None) else None
        return self.model.tool_frames(self.theta, Q, self.torques(Q), d)


def load_calibrated(ctx: RunContext, path: Path | None = None) -> CalibratedRobot:
    path = path or ctx.run / IDENTIFIED
    ident = Identified.read(path, rerun=Identified.remake(ctx.run))
    T = np.array(ident.tracker_to_base["matrix"], float)
    theta = np.array(ident.theta, float)
    terms = ident.model.split("+")
    if T.shape != (4, 4) or theta.shape != (ctx.model.n_params,) or not np.all(np.isfinite(theta)):
        raise CalibError(f"does not fit this run's model ({ctx.model.n_params} parameters); rerun "
                         f"`calib identify {ctx.run}`", path)
    return CalibratedRobot(ctx, ctx.model.with_base(T), theta, "compliance" in terms, "backlash" in terms)
