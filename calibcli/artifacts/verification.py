"""RUN/verification.yaml (`calib verify`): errors on the verification poses, nominal vs calibrated model."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .base import Artifact

STATS = ("mean", "rms", "median", "max")


@dataclass(frozen=True, kw_only=True)
class Verification(Artifact):
    SCHEMA = "calib/verification"
    STAGE = "verify"

    poses: int
    readings: int
    markers: list[str]
    model: str
    nominal: dict[str, float]  # mean, rms, max, median [m]
    calibrated: dict[str, float]
    improvement_percent: float | None
    per_marker: dict[str, dict[str, dict[str, float]]]
    per_pose: list[dict[str, Any]]  # pose, nominal [m per marker, None = not seen], calibrated
    plot: str | None = None  # the figure, relative to RUN
    timing: dict[str, float]

    def summary_rows(self) -> list[tuple[str, str]]:
        """Errors in mm: 'nominal -> calibrated' per statistic."""
        return [(k, f"{1e3 * self.nominal[k]:.4f} -> {1e3 * self.calibrated[k]:.4f}") for k in STATS]

    def error_rows(self) -> list[list[str]]:
        """(statistic, nominal, calibrated) in mm: the verify command's table."""
        return [[k, f"{1e3 * self.nominal[k]:.4f}", f"{1e3 * self.calibrated[k]:.4f}"] for k in STATS]
