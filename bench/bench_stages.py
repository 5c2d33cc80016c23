"""Issue 6: each stage's time on the example cells next to the source paper's Table I, and accuracy."""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from common import ROOT, Row, calib

PAPER = {  # the source paper's Table I: UR10e, Panda
    "ur10e": {"model": "45 min", "measure": "6.0 h", "identify": "17 min", "accuracy": "14.4 -> 2.03 mm (85.9 %)"},
    "panda": {"model": "55 min", "measure": "3.1 h", "identify": "22 min", "accuracy": "7.66 -> 1.63 mm (78.7 %)"},
}
REPEATS = 3


def _timed(args: list, repeats: int = REPEATS) -> float:
    """Median wall time of a calib command over `repeats` runs, start-up included."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        calib(*args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def pipeline(cell: Path, tmp: Path) -> list[Row]:
    name = cell.parent.name
    run = tmp / name
    paper = PAPER[name]
    rows = [Row("model", f"{name}: calib model (s)", f"{_timed(['model', run, '--cell', cell]):.2f}",
                f"paper: {paper['model']}", None)]
    have_design = calib("sample", run, check=False).returncode != 2
    if have_design:
        rows.append(Row("sample", f"{name}: calib sample (s)", f"{_timed(['sample', run], 1):.2f}", "paper: (part of measurements)", None))
        rows.append(Row("select", f"{name}: calib select (s)", f"{_timed(['select', run], 1):.2f}", "paper: (part of measurements)", None))
        calib("select", run, "--set", "verification")
        cal_args, ver_args = [], []
    else:
        cal_args, ver_args = ["--poses", "90"], ["--poses", "30"]
    t = _timed(["measure", run, "--driver", "sim", "--restart", *cal_args])
    rows.append(Row("measure", f"{name}: calib measure, simulated robot (s)", f"{t:.2f}",
                    f"paper: {paper['measure']} (real robot)", None))
    calib("measure", run, "--driver", "sim", "--set", "verification", "--restart", *ver_args)
    t = _timed(["identify", run])
    rows.append(Row("identify", f"{name}: calib identify (s)", f"{t:.2f}", f"paper: {paper['identify']}", None))
    t = _timed(["verify", run, "--no-plot"])
    rows.append(Row("verify", f"{name}: calib verify (s)", f"{t:.2f}", "", None))
    import yaml

    doc = yaml.safe_load((run / "verification.yaml").read_text())
    acc = (f"{1e3 * doc['nominal']['mean']:.2f} -> {1e3 * doc['calibrated']['mean']:.3f} mm "
           f"({doc['improvement_percent']:.1f} %)")
    rows.append(Row("verify", f"{name}: mean error nominal -> calibrated (simulated)", acc,
                    f"paper: {paper['accuracy']}", None))
    return rows


def rows() -> list[Row]:
    out: list[Row] = []
    with tempfile.TemporaryDirectory() as d:
        for cell in (ROOT / "example_cell/ur10e/cell.yaml", ROOT / "example_cell/panda/cell.yaml"):
            out += pipeline(cell, Path(d))
    return out


if __name__ == "__main__":
    from run_all import print_rows

    print_rows(rows())
