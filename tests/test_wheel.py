"""calib installs like any other package: `pip install .` (not editable) and a built wheel, into a
fresh venv, offline from the wheels `make install` put in .venv/wheelhouse; then `calib model` and
the demo pipeline run from that install (not from this source tree)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
WHEELHOUSE = REPO / ".venv" / "wheelhouse"
CELL = REPO / "example_cell" / "ur10e" / "cell.yaml"
SOURCES = ("pyproject.toml", "setup.py", "README.md", "calibcli", "stages", "schemas")


def _env() -> dict[str, str]:
    """No pip configuration (its extra indexes, find-links) and nothing of this tree on the path."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("PIP_") and k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_CONFIG_FILE"] = os.devnull
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    return env


def _run(args: list, cwd: Path, timeout: float = 300) -> str:
    res = subprocess.run([str(a) for a in args], cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout)
    assert res.returncode == 0, f"{' '.join(map(str, args))} failed ({res.returncode}):\n{res.stdout}\n{res.stderr}"
    return res.stdout


@pytest.fixture(scope="module")
def wheelhouse() -> Path:
    if not WHEELHOUSE.is_dir() or not any(WHEELHOUSE.glob("setuptools-*.whl")):
        if os.environ.get("CI"):
            pytest.fail(f"{WHEELHOUSE} lacks calib's dependencies as wheels; `make install` makes it")
        pytest.skip(f"{WHEELHOUSE} not made yet (rerun `make install`)")
    return WHEELHOUSE


@pytest.fixture(scope="module")
def source(tmp_path_factory) -> Path:
    """A copy of the files a source distribution holds (so builds leave this tree untouched)."""
    dst = tmp_path_factory.mktemp("src") / "calib"
    dst.mkdir()
    for name in SOURCES:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(src, dst / name)
    return dst


def test_pip_install_and_wheel_in_a_fresh_venv(tmp_path, wheelhouse, source):
    offline = ["--no-index", "--find-links", wheelhouse]
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv], tmp_path)
    pip, calib = [venv / "bin" / "python", "-m", "pip"], venv / "bin" / "calib"

    # 1. `pip install .` from the source, not editable, with its dependencies
    _run(pip + ["install", "--quiet", "--no-compile", *offline, source], tmp_path, timeout=600)
    where = _run([venv / "bin" / "python", "-c", "import calibcli, stages; print(calibcli.__file__, stages.__file__)"],
                 tmp_path)
    assert str(REPO) not in where and str(venv) in where
    _run([calib, "model", tmp_path / "runs" / "pip", "--cell", CELL], tmp_path)
    assert (tmp_path / "runs" / "pip" / "model.yaml").is_file()

    # 2. a wheel built from the source, replacing that install
    dist = tmp_path / "dist"
    _run(pip + ["wheel", "--quiet", "--no-deps", *offline, "-w", dist, source], tmp_path)
    wheels = list(dist.glob("calib-*.whl"))
    assert len(wheels) == 1
    _run(pip + ["install", "--quiet", "--no-compile", "--no-deps", "--force-reinstall", wheels[0]], tmp_path)

    # the demo pipeline (the Makefile's `demo`) from the wheel, and every export format
    run = tmp_path / "runs" / "demo"
    for args in (["model", run, "--cell", CELL], ["sample", run], ["select", run],
                 ["select", run, "--set", "verification"], ["measure", run, "--driver", "sim", "--restart"],
                 ["measure", run, "--driver", "sim", "--set", "verification", "--restart"],
                 ["identify", run], ["verify", run], ["export-urdf", run]):
        _run([calib, *args], tmp_path)
    for fmt in ("ur", "xacro", "tf"):
        _run([calib, "export-urdf", run, "--format", fmt], tmp_path)
    for name in ("model.yaml", "samples.csv", "selection.csv", "measurements/calibration.csv",
                 "identified.yaml", "verification.yaml", "calibrated.urdf", "report/index.html",
                 "ur_kinematics.yaml", "calibration.xacro", "tracker_tf.yaml"):
        assert (run / name).is_file(), name
    # the Python API from the installed package
    shape = _run([venv / "bin" / "python", "-c", "import sys; from calibcli.api import open_run; "
                  "m, t = open_run(sys.argv[1]).predict([[0.1] * 6, [0.2] * 6]); print(m.shape, t.shape)", run],
                 tmp_path)
    assert shape.split() == ["(2,", "7,", "3)", "(2,", "4,", "4)"]
