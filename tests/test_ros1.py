"""`--driver ros` against a real ROS 1 graph: rosmaster, a simulated arm and mocap (rospy nodes around
a known true robot), calib's ROS bridge, `rosbag record`; then `--driver rosbag` on that bag.
Kills of the bridge, the arm node and the master; bad topics, joints, a silent tracker, a stuck joint."""

from __future__ import annotations

import io
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import SMALL_ARM_CELL, SMALL_ARM_URDF, write_cell
from ros_graph import RosGraph, children_of, require_ros1

from calibcli.artifacts import split_csv_header

CALIB = str(Path(sys.executable).with_name("calib"))
MARKERS = ("m1", "m2", "m3", "m4")
FAST = {"speed": 2.0, "min_move_time": 0.3, "settle": 0.25, "window": 0.5, "topic_timeout": 5.0,
        "silence_timeout": 1.5, "timeout": 6.0, "settle_timeout": 4.0}


@pytest.fixture(autouse=True)
def _ros1() -> None:
    require_ros1()


def ros_section(**over) -> dict:
    return {"command": "/arm_controller/command", "markers": {m: f"/mocap/{m}" for m in MARKERS}} | FAST | over


def make_run(folder: Path, ros: dict, rosbag: dict | None = None, poses: int | None = None) -> Path:
    """A small-arm run with measure.ros (and measure.rosbag); a selection of `poses` when given."""
    from stages.model import run_model
    from stages.sample import run_sample
    from stages.select import run_select

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "robot.urdf").write_text(SMALL_ARM_URDF, encoding="utf-8")
    measure = {"ros": ros} | ({"rosbag": rosbag} if rosbag else {})
    cell = write_cell(folder, dict(SMALL_ARM_CELL) | {"measure": measure})
    run = folder / "run"
    run_model(run, cell, configurations=10)
    if poses:
        run_sample(run, random=400, seed=1, plot=False)
        run_select(run, count=poses)
    return run


def rows(run: Path, name: str = "measurements/calibration.csv") -> pd.DataFrame:
    body = split_csv_header((run / name).read_text(encoding="utf-8"))[1]
    return pd.read_csv(io.StringIO(body), dtype={"pose": str, "message": str}, keep_default_na=False, na_values=[""])


def calib(graph: RosGraph, *args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    return subprocess.run([CALIB, *args], env=graph.env, capture_output=True, text=True, timeout=timeout)


def one_line(res: subprocess.CompletedProcess) -> str:
    """The error of a failed calib run: exit 1, one line, no traceback."""
    out = (res.stdout + res.stderr).strip()
    assert res.returncode == 1, out
    assert "Traceback" not in out and len(out.splitlines()) == 1, out
    return out


def start_cell(graph: RosGraph, run: Path, arm: tuple[str, ...] = (), mocap: tuple[str, ...] = ()) -> None:
    graph.master()
    graph.sim("arm", "arm", run, *arm)
    graph.sim("mocap", "mocap", run, "--dropouts", "0.05", *mocap)
    graph.wait_topics(["/joint_states", "/mocap/m1", "/mocap/m4"])


@pytest.fixture
def graph(tmp_path: Path):
    g = RosGraph(tmp_path / "ros")
    try:
        yield g
    finally:
        g.close()


def estimates(run: Path) -> pd.DataFrame:
    doc = yaml.safe_load((run / "identified.yaml").read_text(encoding="utf-8"))
    return pd.DataFrame(doc["parameters"]).set_index("name")


def test_live_campaign_recorded_by_rosbag_is_reproduced_from_the_bag(tmp_path: Path, graph: RosGraph) -> None:
    from stages.identify import IdentifyOptions, run_identify

    rosbag = {"joint_states": "/joint_states", "markers": {m: f"/mocap/{m}" for m in MARKERS},
              "min_duration": 0.5, "edge": 0.05, "unmatched": "drop"}
    # a long window after a short settle: the bag's plateaus average nearly the samples the bridge did
    run = make_run(tmp_path / "live", ros_section(settle=0.1, window=1.0), rosbag, poses=16)
    start_cell(graph, run, mocap=("--outliers", "0.01"))
    bag = tmp_path / "campaign.bag"
    graph.spawn("record", ["rosbag", "record", "-O", str(bag), "/joint_states", *[f"/mocap/{m}" for m in MARKERS]])
    time.sleep(1.5)  # rosbag subscribes before the first move
    live = calib(graph, "measure", str(run), "--driver", "ros")
    assert live.returncode == 0, live.stdout + live.stderr + graph.tail()
    time.sleep(0.5)
    graph.stop("record")
    r = rows(run)
    plan = rows(run, "selection.csv")
    assert list(r["pose"]) == list(plan["pose"]) and set(r["status"]) == {"ok"}
    q_cols = [f"q_{j}" for j in ("j1", "j2", "j3", "j4")]
    assert np.abs(r[q_cols].to_numpy() - plan[q_cols].to_numpy()).max() < 1.1e-3  # goal_tolerance
    run_identify(run, IdentifyOptions())
    est_live = estimates(run)
    assert bag.is_file()

    # the bag, written by ROS's own rosbag, replayed into a second run of the same cell and plan
    shutil.copytree(run.parent, tmp_path / "replay", ignore=shutil.ignore_patterns("measurements", "identified*"))
    replay = tmp_path / "replay" / "run"
    res = subprocess.run([CALIB, "measure", str(replay), "--driver", "rosbag", "--bag", str(bag)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    head, _ = split_csv_header((replay / "measurements" / "calibration.csv").read_text())
    info = head["rosbag"]
    assert info["unreached"] == [] and info["matched"] == 16, info
    assert abs(info["clock_offset"]["seconds"]) < 0.03, info  # one clock: the estimate finds no offset
    b = rows(replay)
    assert sorted(b["pose"]) == sorted(plan["pose"]) and set(b["status"]) == {"ok"}
    by_pose = b.set_index("pose").loc[list(r["pose"])]
    assert np.abs(by_pose[q_cols].to_numpy() - r[q_cols].to_numpy()).max() < 1e-9  # the same joint states
    run_identify(replay, IdentifyOptions())
    est_bag = estimates(replay)
    est = est_live[est_live["status"] == "estimated"]
    diff = (est_bag.loc[est.index, "estimate"] - est["estimate"]).abs()
    se = np.hypot(est["std_error"], est_bag.loc[est.index, "std_error"])  # two estimates, each with its error
    assert (diff <= se).all(), (diff / se).sort_values().tail(6).to_dict()


def _kill_during(graph: RosGraph, run: Path, after_rows: int, kill) -> str:
    """Start the campaign, kill something once `after_rows` rows are on disk, return calib's error line."""
    proc = subprocess.Popen([CALIB, "measure", str(run), "--driver", "ros", "--poses", "8"], env=graph.env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    path = run / "measurements" / "calibration.csv"
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and proc.poll() is None:
            if path.exists() and len(rows(run)) >= after_rows:
                kill(proc)
                break
            time.sleep(0.1)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    res = subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
    return one_line(res)


def test_killing_the_bridge_the_arm_or_the_master_stops_and_resumes(tmp_path: Path, graph: RosGraph) -> None:
    run = make_run(tmp_path / "kill", ros_section())
    start_cell(graph, run)

    def kill_bridge(proc: subprocess.Popen) -> None:
        for pid in children_of(proc.pid):
            os.kill(pid, signal.SIGKILL)

    msg = _kill_during(graph, run, 2, kill_bridge)
    assert "the bridge" in msg and "exited with code -9" in msg, msg
    msg = _kill_during(graph, run, 4, lambda p: graph.kill("arm"))
    assert "no sensor_msgs/JointState on /joint_states" in msg and "robot driver" in msg, msg
    graph.sim("arm", "arm", run)
    graph.wait_topics(["/joint_states"])
    msg = _kill_during(graph, run, 6, lambda p: graph.kill("master"))
    assert "the ROS master http://127.0.0.1:" in msg and "does not answer" in msg, msg
    for name in ("arm", "mocap"):
        graph.kill(name)
    start_cell(graph, run)
    res = calib(graph, "measure", str(run), "--driver", "ros", "--poses", "8")
    assert res.returncode == 0, res.stdout + res.stderr
    r = rows(run)
    assert list(r["pose"]) == [f"c{i:03d}" for i in range(1, 9)], r["pose"]  # none lost, none twice
    assert set(r["status"]) == {"ok"}


def test_bad_graphs_are_one_line_errors(tmp_path: Path, graph: RosGraph) -> None:
    run = make_run(tmp_path / "bad", ros_section())
    start_cell(graph, run)
    graph.sim("arm2", "arm", run, "--joint-states", "/arm2/joint_states", "--command", "/arm2/command",
              "--hide", "j4", "--truth", "/arm2/truth")
    graph.wait_topics(["/arm2/joint_states"])
    cases = [(ros_section(markers={"m1": "/mocap/nope"}), ["no node publishes /mocap/nope", "published topics:",
                                                           "/joint_states (sensor_msgs/JointState)"]),
             (ros_section(joint_states="/mocap/m1"), ["topic /mocap/m1 carries geometry_msgs/PointStamped, "
                                                      "not sensor_msgs/JointState"]),
             (ros_section(markers={"m1": "/joint_states"}), ["topic /joint_states (m1) carries sensor_msgs/JointState"]),
             (ros_section(command="/no_controller"), ["no node subscribes to /no_controller",
                                                      "/arm_controller/command"]),
             (ros_section(joint_states="/arm2/joint_states", command="/arm2/command"),
              ["topic /arm2/joint_states has no joint j4 (a calibrated joint); it has: gripper_finger, j1, j2, j3"])]
    for k, (ros, wants) in enumerate(cases):
        r = make_run(tmp_path / f"bad{k}", ros | {"topic_timeout": 2.0})
        msg = one_line(calib(graph, "measure", str(r), "--driver", "ros", "--poses", "2"))
        for want in wants:
            assert want in msg, msg
        assert len(rows(r)) == 0  # nothing half-written: the header only


def test_silent_tracker_and_stuck_joint_are_statuses(tmp_path: Path, graph: RosGraph) -> None:
    from calibcli.run import load_context  # noqa: I001
    from stages.measure import load_plan

    run = make_run(tmp_path / "faults", ros_section(timeout=3.0))
    plan, _ = load_plan(load_context(run), "calibration", 5, 0)
    Q = np.stack([p.q for p in plan])
    stuck = int(np.argmax(Q[:, 2]))  # the pose with the highest j3: the arm stops below it
    stop = float(np.sort(Q[:, 2])[-2] + Q[stuck, 2]) / 2
    hidden = next(k for k in range(len(plan)) if k != stuck)
    j1 = Q[hidden, 0]
    start_cell(graph, run, arm=("--stop", f"j3={stop}"), mocap=("--occlude", f"j1:{j1 - 2e-3}:{j1 + 2e-3}"))
    res = calib(graph, "measure", str(run), "--driver", "ros", "--poses", "5")
    assert res.returncode == 0, res.stdout + res.stderr
    r = rows(run)
    final = r.drop_duplicates("pose", keep="last").set_index("pose")
    assert len(final) == 5 and len(r) == 7  # every pose once, the two failures retried once
    want = {p.pose: "ok" for p in plan} | {plan[stuck].pose: "timeout", plan[hidden].pose: "tracker_lost"}
    assert final["status"].to_dict() == want
    assert "joint j3 still" in final.loc[plan[stuck].pose, "message"]
    assert "no marker had" in final.loc[plan[hidden].pose, "message"]
    assert abs(final.loc[plan[stuck].pose, "q_j3"] - stop) < 1e-6  # where the arm really is


def test_marker_array_and_rigid_body_trackers(tmp_path: Path, graph: RosGraph) -> None:
    """The tracker as one MarkerArray, then as a PoseStamped rigid body: markers where the true robot has them."""
    from calibcli.run import load_context
    from calibcli.simulation import load_truth

    points = {m: SMALL_ARM_CELL["markers"][m] for m in ("m1", "m2", "m3")}
    variants = {"array": {"marker_array": "/mocap/markers"},
                "body": {"rigid_body": {"topic": "/mocap/tool/pose", "points": points}}}
    graph.master()
    for k, (kind, tracker) in enumerate(variants.items()):
        ros = {key: v for key, v in ros_section().items() if key != "markers"} | tracker
        run = make_run(tmp_path / kind, ros)
        if k == 0:
            graph.sim("arm", "arm", run)
        graph.sim("mocap", "mocap", run, "--publish", kind)
        graph.wait_topics(["/joint_states", next(iter(graph_topics(tracker)))])
        res = calib(graph, "measure", str(run), "--driver", "ros", "--poses", "3")
        assert res.returncode == 0, res.stdout + res.stderr + graph.tail()
        graph.kill("mocap")
        r = rows(run)
        assert list(r["status"]) == ["ok"] * 3
        ctx, truth = load_context(run), load_truth(run)
        Q = r[[f"q_{j}" for j in ("j1", "j2", "j3", "j4")]].to_numpy()
        if kind == "array":
            want = truth.markers(ctx, Q, None)
            names = MARKERS
        else:
            T = ctx.model.with_base(truth.tracker_to_base).tool_frames(truth.theta, Q)
            want = np.einsum("nij,mj->nmi", T[:, :3, :3], np.array(list(points.values()))) + T[:, None, :3, 3]
            names = tuple(points)
            assert r["m4_x"].isna().all()  # not a point of the rigid body: never seen
        got = np.stack([r[[f"{m}_x", f"{m}_y", f"{m}_z"]].to_numpy() for m in names], axis=1)
        assert np.abs(got - want).max() < 2e-4, np.abs(got - want).max()  # noise 1e-4 per sample, ~25 samples


def graph_topics(tracker: dict) -> list[str]:
    if "marker_array" in tracker:
        return [tracker["marker_array"]]
    return [tracker["rigid_body"]["topic"]]
