"""Makefile batch runs: stage targets chain through artifacts and redo only what changed."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CALIB = Path(sys.executable).with_name("calib")

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="GNU make is not installed")


def make(tmp_path: Path, *args: str, dry: bool = False) -> list[str]:
    """Run make in the repo with this environment's calib and a run folder under tmp_path."""
    stamp = tmp_path / "installed"
    if not stamp.exists():
        stamp.touch()
        os.utime(stamp, (2_000_000_000, 2_000_000_000))  # newer than pyproject.toml: no reinstall
    cmd = ["make", "--no-print-directory", "-C", str(ROOT), f"CALIB={CALIB}", f"STAMP={stamp}",
           f"RUNS={tmp_path / 'runs'}", *args] + (["-n"] if dry else [])
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    return [line for line in res.stdout.splitlines() if str(CALIB) in line]


def stages(lines: list[str]) -> list[str]:
    return [line.split(str(CALIB))[1].split()[0] for line in lines]


def small_cell(folder: Path) -> Path:
    """The example UR10e cell with a 3-per-joint grid, copied with its URDF."""
    folder.mkdir(parents=True)
    for f in ("ur10e.urdf", "cell.yaml"):
        shutil.copy(ROOT / "example_cell/ur10e" / f, folder / f)
    cell = folder / "cell.yaml"
    cell.write_text(cell.read_text().replace("per_joint: 5", "per_joint: 3"))
    return cell


def test_a_simulated_run_builds_then_redoes_only_what_changed(tmp_path):
    cell = small_cell(tmp_path / "cells" / "ur")
    target = f"{tmp_path}/runs/ur/calibrated.urdf"
    done = stages(make(tmp_path, target, f"CELL={cell}"))
    assert done[0] == "model" and done[-1] == "export-urdf"
    assert sorted(done) == sorted(["model", "sample", "select", "select", "measure", "measure", "identify",
                                   "verify", "export-urdf"])
    run = tmp_path / "runs" / "ur"
    for artifact in ("model.yaml", "samples.csv", "selection.csv", "measurements/calibration.csv",
                     "identified.yaml", "verification.yaml", "calibrated.urdf"):
        assert (run / artifact).is_file(), artifact
    assert stages(make(tmp_path, target, f"CELL={cell}", dry=True)) == []  # everything up to date
    ver = run / "measurements" / "verification.csv"
    newest = max(f.stat().st_mtime for f in run.rglob("*") if f.is_file())  # later than every artifact,
    os.utime(ver, (ver.stat().st_atime, newest + 10))  # however long the pipeline took to write them
    assert stages(make(tmp_path, target, f"CELL={cell}", dry=True)) == ["verify", "export-urdf"]


def test_all_runs_visits_every_cell_with_its_own_data_and_options(tmp_path):
    cells = tmp_path / "cells"
    for name in ("line1-ur10e", "line2-ur10e", "lab-ur10e"):
        small_cell(cells / name)
    (cells / "line1-ur10e" / "calibration.csv").write_text("pose\n")
    (cells / "lab-ur10e" / "identify.args").write_text("--model geometric+compliance\n")
    lines = make(tmp_path, "all-runs", f"CELLS_DIR={cells}", dry=True)
    text = "\n".join(lines)
    for name in ("line1-ur10e", "line2-ur10e", "lab-ur10e"):
        assert f"model {tmp_path}/runs/{name} --cell {cells}/{name}/cell.yaml" in text
    assert f"--driver csv --file {cells}/line1-ur10e/calibration.csv" in text
    assert f"xargs {CALIB} identify {tmp_path}/runs/lab-ur10e  < {cells}/lab-ur10e/identify.args" in text
    assert any(line.rstrip().endswith(f"identify {tmp_path}/runs/line2-ur10e") for line in lines)


def test_a_data_folder_never_executes_anything(tmp_path):
    """identify.args reaches calib as arguments (xargs, no shell); unsafe folder names are refused."""
    cells = tmp_path / "cells"
    small_cell(cells / "ur")
    pwned = tmp_path / "PWNED"
    (cells / "ur" / "identify.args").write_text(f"--solver svd; touch {pwned} #\n")
    lines = make(tmp_path, "all-runs", f"CELLS_DIR={cells}", dry=True)
    identify = next(line for line in lines if " identify " in line)
    res = subprocess.run(identify, shell=True, capture_output=True, text=True, timeout=120)  # as make runs it
    assert res.returncode != 0 and not pwned.exists(), res.stderr
    assert "touch" in res.stderr  # calib saw `touch` as an argument it refuses

    evil = cells / "x;touch PWNED2"
    small_cell(evil)
    res = subprocess.run(["make", "--no-print-directory", "-C", str(ROOT), f"CALIB={CALIB}", f"CELLS_DIR={cells}",
                          f"RUNS={tmp_path / 'runs'}", "all-runs", "-n"], capture_output=True, text=True, timeout=60)
    assert res.returncode != 0 and "have characters a shell reads" in res.stderr
    assert not (ROOT / "PWNED2").exists()
