"""Shared helpers of the benchmarks: timing, running calib, the result row format."""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATASETS = ROOT.parent / "shared" / "datasets"
CALIB = str(Path(sys.executable).with_name("calib"))


@dataclass(frozen=True)
class Row:
    """One line of the benchmark table."""

    stage: str
    figure: str
    value: str
    target: str
    ok: bool | None  # None: informative, no target

    @property
    def status(self) -> str:
        return "-" if self.ok is None else ("PASS" if self.ok else "FAIL")


def calib(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """Run the calib CLI of this environment."""
    res = subprocess.run([CALIB, *map(str, args)], capture_output=True, text=True)
    if check and res.returncode != 0:
        raise RuntimeError(f"calib {' '.join(map(str, args))} failed: {res.stderr.strip()}")
    return res


def median_seconds(fn, repeats: int = 5) -> float:
    """Median wall time of fn() over `repeats` runs."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)
