"""`--driver exec`: the JSON-lines bridge protocol, the reference sim bridge, statuses, bad bridges,
and driver plugins through entry points."""

from __future__ import annotations

import io
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import SMALL_ARM_CELL, SMALL_ARM_URDF, write_cell
from typer.testing import CliRunner

from calibcli.artifacts import split_csv_header
from calibcli.errors import CalibError

BRIDGE = f"{sys.executable} -m calibcli.bridges.sim_bridge {{run}}"


@pytest.fixture
def run(tmp_path: Path) -> Path:
    """A small-arm run folder."""
    from stages.model import run_model

    (tmp_path / "robot.urdf").write_text(SMALL_ARM_URDF, encoding="utf-8")
    cell = write_cell(tmp_path, dict(SMALL_ARM_CELL) | {"measure": {"exec": {"settle_timeout": 0.5}}})
    run_model(tmp_path / "run", cell, configurations=10)
    return tmp_path / "run"


def rows(path: Path) -> pd.DataFrame:
    body = split_csv_header(path.read_text(encoding="utf-8"))[1]
    return pd.read_csv(io.StringIO(body), dtype={"pose": str, "message": str}, keep_default_na=False,
                       na_values=[""])


def measure(run: Path, command: str, poses: int = 8, **kw):
    from stages.measure import run_measure

    return run_measure(run, "exec", options={"command": command} | kw.pop("options", {}), poses=poses, **kw)


def test_sim_bridge_reads_like_the_sim_driver(run: Path) -> None:
    from stages.measure import run_measure

    res = measure(run, BRIDGE + " --outliers 0.2 --dropouts 0.2")
    live = rows(res.path)
    assert res.counts.get("ok", 0) + res.counts.get("tracker_lost", 0) == 8
    run_measure(run, "sim", options={"outliers": 0.2, "dropouts": 0.2}, poses=8, restart=True)
    sim = rows(res.path)
    final = live.drop_duplicates("pose", keep="last").set_index("pose").sort_index()
    sim = sim.set_index("pose").sort_index()
    cols = [c for c in sim.columns if c not in ("time", "message")]
    pd.testing.assert_frame_equal(final[cols], sim[cols])
    assert (run / "measurements" / "calibration.bridge.log").exists()


def test_statuses_retries_and_timeouts(run: Path) -> None:
    faults = "c002=unreachable,c003=lost,c004=hang:2,c005=noisy,c006=timeout"
    res = measure(run, BRIDGE + f" --faults {faults}", retries=1)
    assert res.counts == {"ok": 7, "unreachable": 1}
    r = rows(res.path)
    first = r.drop_duplicates("pose", keep="first").set_index("pose")["status"].to_dict()
    assert first == {"c001": "ok", "c002": "unreachable", "c003": "tracker_lost", "c004": "timeout",
                     "c005": "too_noisy", "c006": "timeout", "c007": "ok", "c008": "ok"}
    assert list(r["pose"][8:]) == ["c003", "c004", "c005", "c006"]  # retried once, now ok
    assert "no answer within" in r["message"][3] and "unreachable" in r["message"][1]
    assert np.isfinite(r.loc[1, "q_j1"])  # a failed pose records where the robot is


def test_no_retry_leaves_failures_on_disk(run: Path) -> None:
    res = measure(run, BRIDGE + " --faults c003=lost", retries=0, poses=4)
    assert res.counts == {"ok": 3, "tracker_lost": 1}
    res = measure(run, BRIDGE, poses=4)  # rerunning retries what failed
    assert res.counts == {"ok": 4} and res.measured_now == 1


def test_crash_keeps_measured_rows_and_resumes(run: Path) -> None:
    with pytest.raises(CalibError, match=r"exited with code 3 during move_to.*simulated crash at pose c004"):
        measure(run, BRIDGE + " --faults c004=crash")
    r = rows(run / "measurements" / "calibration.csv")
    assert list(r["pose"]) == ["c001", "c002", "c003"] and set(r["status"]) == {"ok"}
    res = measure(run, BRIDGE)
    assert res.counts == {"ok": 8} and res.skipped == 3


def test_garbage_answer_is_quoted(run: Path) -> None:
    with pytest.raises(CalibError, match=r"answered 'moving to c002, please wait' to move_to: it is not JSON"):
        measure(run, BRIDGE + " --faults c002=garbage")
    assert len(rows(run / "measurements" / "calibration.csv")) == 1


def test_bridge_answers_checked(run: Path, tmp_path: Path) -> None:
    double = tmp_path / "double.py"
    double.write_text(textwrap.dedent("""
        import json, sys
        for line in sys.stdin:
            r = json.loads(line)
            a = {"id": r["id"], "ok": True}
            if r["op"] == "read_joints":
                a["q"] = {"j1": 0.1, "j2": 0.2, "j3": 0.05}
            print(json.dumps(a), flush=True)
    """), encoding="utf-8")
    with pytest.raises(CalibError, match="lacks joint j4"):
        measure(run, f"{sys.executable} {double}")


def test_cli_errors_are_one_line(run: Path) -> None:
    from calibcli.app import app

    cases = [(["--command", "/nonexistent/bridge"], "cannot start the bridge"),
             ([], "--driver exec needs --command"),
             (["--command", f"{sys.executable} -c 'import sys; sys.exit(7)'"], "exited with code 7 during hello")]
    for extra, want in cases:
        res = CliRunner().invoke(app, ["measure", str(run), "--driver", "exec", "--poses", "2"] + extra)
        assert res.exit_code == 1, res.output
        assert want in res.output and "Traceback" not in res.output, res.output
        assert len(res.output.strip().splitlines()) == 1, res.output


def test_driver_plugin_through_entry_point(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A user's package adds --driver mydevice by declaring a calib.drivers entry point."""
    from calibcli.drivers import available_drivers, load_driver

    site = tmp_path / "site"
    (site / "mydevice_pkg").mkdir(parents=True)
    (site / "mydevice_pkg" / "__init__.py").write_text(textwrap.dedent("""
        from calibcli.drivers.sim import SimDriver

        class MyDevice(SimDriver):
            name = "mydevice"
    """), encoding="utf-8")
    info = site / "mydevice_pkg-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: mydevice-pkg\nVersion: 0.1\n", encoding="utf-8")
    (info / "entry_points.txt").write_text("[calib.drivers]\nmydevice = mydevice_pkg:MyDevice\n", encoding="utf-8")
    monkeypatch.syspath_prepend(str(site))
    assert {"mydevice", "sim", "csv", "rosbag", "exec"} <= set(available_drivers())
    assert load_driver("mydevice").__name__ == "MyDevice"
    assert load_driver("exec").__name__ == "ExecDriver" and load_driver("rosbag").__name__ == "RosbagDriver"
