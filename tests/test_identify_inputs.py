"""`calib identify` refusing bad input with one line and no identified.yaml: too few poses, no
measurements, duplicate poses, text or NaN in numbers, missing columns, other joints, stale inputs."""

from __future__ import annotations

import pytest
import yaml
from core_fixtures import cell_variant, cli, err_text, identify, make_model, sim_run


def test_too_few_poses(tmp_path):
    run = sim_run(tmp_path / "run", poses=2)
    r = cli("identify", run)
    assert r.exit_code == 1
    msg = err_text(r).strip()
    assert len(msg.splitlines()) == 1
    assert "calibration.csv" in msg and "2 usable poses" in msg
    assert "at least" in msg and "poses are needed" in msg
    assert not (run / "identified.yaml").exists()


def test_measurements_missing(tmp_path):
    run = make_model(tmp_path / "run")
    r = cli("identify", run)
    assert r.exit_code == 1
    assert "calib measure" in err_text(r)
    assert not (run / "identified.yaml").exists()


def _edit_body(path, edit):
    """Apply edit(list of body lines) to a measurement file, keeping its header lines."""
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    head = [ln for ln in lines if ln.startswith("#")]
    body = [ln for ln in lines if not ln.startswith("#")]
    path.write_text("".join(head + edit(body)), encoding="utf-8")


@pytest.fixture
def measured(tmp_path):
    return sim_run(tmp_path / "run", poses=30)


def _identify_fails(run):
    r = cli("identify", run)
    assert r.exit_code == 1, r.output
    msg = err_text(r).strip()
    assert len(msg.splitlines()) == 1, msg
    assert not (run / "identified.yaml").exists()
    return msg


def test_duplicate_pose_in_measurements(measured):
    _edit_body(measured / "measurements" / "calibration.csv", lambda b: b + [b[3]])
    msg = _identify_fails(measured)
    assert "pose id 'c003' appears twice" in msg and "calibration.csv" in msg


def test_text_in_measurement_number(measured):
    def edit(b):
        cells = b[5].split(",")
        cells[6] = "abc"  # a joint column (pose, kind, status, time, q_pan, q_lift, q_elbow)
        b[5] = ",".join(cells)
        return b
    _edit_body(measured / "measurements" / "calibration.csv", edit)
    msg = _identify_fails(measured)
    assert "'abc' is not a number" in msg and "row 5" in msg and "column q_elbow_joint" in msg


@pytest.mark.parametrize("value, expect", [("nan", "'nan' is not a number"), ("", "joint value is missing")])
def test_nan_or_blank_joint_in_measurements(measured, value, expect):
    def edit(b):
        cells = b[2].split(",")
        cells[4] = value
        b[2] = ",".join(cells)
        return b
    _edit_body(measured / "measurements" / "calibration.csv", edit)
    msg = _identify_fails(measured)
    assert expect in msg and "q_shoulder_pan_joint" in msg
    assert "row 2" in msg or "pose c002" in msg


def test_missing_column_in_measurements(measured):
    def edit(b):
        out = []
        for ln in b:
            cells = ln.rstrip("\n").split(",")
            out.append(",".join(cells[:5] + cells[6:]) + "\n")  # drop q_shoulder_lift_joint
        return out
    _edit_body(measured / "measurements" / "calibration.csv", edit)
    msg = _identify_fails(measured)
    assert "column 'q_shoulder_lift_joint' is missing" in msg


def test_measurements_of_other_joints(tmp_path, measured):
    """A measurement file whose header lists a joint the model does not know."""
    path = measured / "measurements" / "calibration.csv"
    text = path.read_text(encoding="utf-8")
    assert "wrist_3_joint]" in text
    path.write_text(text.replace("wrist_3_joint]", "wrist_3_joint, gripper_joint]", 1), encoding="utf-8")
    msg = _identify_fails(measured)
    assert "gripper_joint" in msg and "does not know" in msg


def test_stale_measurements_refused(tmp_path):
    """identify refuses a model.yaml rebuilt from another cell after measuring (inputs changed)."""
    cell = cell_variant(tmp_path / "cell")
    run = sim_run(tmp_path / "run", cell=cell, poses=30)
    identify(run)
    doc = yaml.safe_load(cell.read_text())
    doc["markers"]["m1"] = [0.07, -0.013, 0.032]
    cell.write_text(yaml.safe_dump(doc, sort_keys=False))
    r = cli("identify", run)
    assert r.exit_code == 1
    assert "model.yaml" in err_text(r) or "cell" in err_text(r)
