"""Marker sources a bridge reads the tracker from: each averages a window of frames into one reading.

`open_tracker(settings, host)` builds the source named by `measure.franky.tracker.source`:
  franky-sim   the mocap of calib's simulated Franka cell (calibcli.bridges.franky_sim_cell): TCP on the
               robot's address, the true marker points plus noise
"""

from __future__ import annotations

import json
import socket
from dataclasses import dataclass
from typing import Any

import numpy as np

SOURCES = ("franky-sim",)


class TrackerError(Exception):
    """The tracker could not be read (the pose becomes tracker_lost, the campaign goes on)."""


@dataclass(frozen=True)
class Averaged:
    """One pose's reading: per marker its mean position (None: not seen) and spread [m]."""

    markers: dict[str, list[float] | None]
    std: dict[str, float | None]


def average(frames: dict[str, list[list[float]]], names: list[str], min_samples: int) -> Averaged:
    """Mean of each marker's samples and their spread (RMS over x, y, z of the standard deviation)."""
    markers: dict[str, list[float] | None] = {}
    std: dict[str, float | None] = {}
    for m in names:
        s = np.asarray(frames.get(m) or [], float).reshape(-1, 3)
        s = s[np.isfinite(s).all(axis=1)]
        if len(s) < min_samples:
            markers[m], std[m] = None, None
            continue
        markers[m] = [float(c) for c in s.mean(axis=0)]
        std[m] = float(np.sqrt(np.mean(s.var(axis=0, ddof=1)))) if len(s) > 1 else None
    return Averaged(markers, std)


class SimMocap:
    """The simulated cell's mocap: asks for `window` s of frames at `rate` Hz per pose."""

    def __init__(self, host: str, port: int, names: list[str], window: float, rate: float, min_samples: int,
                 timeout: float = 10.0):
        self.address = (host, port)
        self.names, self.window, self.rate, self.min_samples = names, window, rate, min_samples
        self.timeout = timeout
        self.sock: socket.socket | None = None
        self.file: Any = None

    def _connect(self) -> None:
        try:
            self.sock = socket.create_connection(self.address, timeout=self.timeout)
        except OSError as exc:
            raise TrackerError(f"no franky-sim mocap at {self.address[0]}:{self.address[1]} ({exc}); start "
                               "`python -m calibcli.bridges.franky_sim_cell RUN` first") from None
        self.file = self.sock.makefile("rw", encoding="utf-8")

    def read(self) -> Averaged:
        """Average one window of mocap frames."""
        if self.file is None:
            self._connect()
        try:
            self.file.write(json.dumps({"window": self.window, "rate": self.rate}) + "\n")
            self.file.flush()
            line = self.file.readline()
        except OSError as exc:
            self.close()
            raise TrackerError(f"the franky-sim mocap stopped answering ({exc})") from None
        if not line:
            self.close()
            raise TrackerError("the franky-sim mocap closed the connection")
        answer = json.loads(line)
        if "error" in answer:
            raise TrackerError(f"the franky-sim mocap refused: {answer['error']}")
        return average(answer["markers"], self.names, self.min_samples)

    def close(self) -> None:
        for f in (self.file, self.sock):
            if f is not None:
                try:
                    f.close()
                except OSError:
                    pass
        self.file = self.sock = None


def open_tracker(cfg: dict[str, Any], host: str, names: list[str]) -> SimMocap:
    """The marker source `cfg` (measure.franky.tracker, already checked) describes."""
    return SimMocap(host, int(cfg.get("port", 1340)), names, float(cfg.get("window", 0.2)),
                    float(cfg.get("rate", 100.0)), int(cfg.get("min_samples", 5)))
