"""A real ROS 1 graph for tests: rosmaster on a free loopback port, rospy nodes, `rosbag record`, each
in its own process group, every one stopped with bounded waits (nothing outlives the test)."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

SYSTEM_PYTHON = "/usr/bin/python3"
NEEDED = ("rosmaster", "rosbag")
HOW = "run `make system-deps` (as root: Debian's ROS 1 packages) to get them"


def require_ros1() -> None:
    """Skip (fail under CI=true) when the ROS 1 tools or Debian's rospy are missing."""
    missing = [t for t in NEEDED if shutil.which(t) is None]
    if not missing:
        probe = subprocess.run([SYSTEM_PYTHON, "-c", "import rospy, trajectory_msgs.msg, visualization_msgs.msg"],
                               capture_output=True, text=True, timeout=60) if os.path.exists(SYSTEM_PYTHON) else None
        if probe is None or probe.returncode != 0:
            missing.append("python3-rospy and the message packages for /usr/bin/python3")
    if missing:
        why = f"ROS 1 is not installed ({', '.join(missing)} missing): {HOW}"
        if os.environ.get("CI") == "true":
            pytest.fail(why)
        pytest.skip(why)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def children_of(pid: int) -> list[int]:
    """Process ids whose parent is `pid` (from /proc)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d.name))
    return out


class RosGraph:
    """rosmaster + named processes; `env` points ROS clients at this master (and at a private ROS_HOME)."""

    def __init__(self, home: Path):
        self.home = home
        home.mkdir(parents=True, exist_ok=True)
        self.port = free_port()
        self.env = dict(os.environ) | {"ROS_MASTER_URI": f"http://127.0.0.1:{self.port}", "ROS_HOSTNAME": "127.0.0.1",
                                       "ROS_HOME": str(home), "ROS_LOG_DIR": str(home / "log"),
                                       "PYTHONUNBUFFERED": "1", "CALIB_PROGRESS": "0"}
        self.env.pop("ROS_IP", None)
        self.procs: dict[str, subprocess.Popen] = {}
        self.logs: dict[str, Path] = {}

    def spawn(self, name: str, argv: list[str]) -> subprocess.Popen:
        """Start a process in its own group, output to home/<name>.log."""
        log = self.home / f"{name}.log"
        with open(log, "ab") as f:
            p = subprocess.Popen(argv, env=self.env, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                 start_new_session=True)
        self.procs[name] = p
        self.logs[name] = log
        return p

    def master(self) -> None:
        self.spawn("master", ["rosmaster", "--core", "-p", str(self.port)])
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            try:
                with socket.create_connection(("127.0.0.1", self.port), timeout=0.5):
                    return
            except OSError:
                time.sleep(0.1)
        raise RuntimeError(f"rosmaster did not start: {self.logs['master'].read_text()[-2000:]}")

    def sim(self, name: str, node: str, run: Path, *args: str) -> None:
        """A simulated arm or mocap node (calib's Python; rospy from the system)."""
        self.spawn(name, [sys.executable, "-m", "calibcli.bridges.ros1_sim", node, str(run), *args])

    def wait_topics(self, topics: list[str], timeout: float = 30.0) -> None:
        """Until every topic has a publisher (asked with rostopic, i.e. through the master)."""
        deadline = time.monotonic() + timeout
        out = ""
        while time.monotonic() < deadline:
            r = subprocess.run(["rostopic", "list"], env=self.env, capture_output=True, text=True, timeout=30)
            out = r.stdout
            if all(t in out.split() for t in topics):
                return
            time.sleep(0.3)
        raise RuntimeError(f"topics {topics} never appeared; graph has: {out}; logs: {self.tail()}")

    def tail(self) -> str:
        return " | ".join(f"{n}: {p.read_text(errors='replace')[-600:]}" for n, p in self.logs.items() if p.exists())

    def kill(self, name: str, sig: int = signal.SIGKILL) -> None:
        """Signal the process group of `name` and wait (bounded) for it."""
        p = self.procs.pop(name, None)
        if p is None:
            return
        try:
            os.killpg(p.pid, sig)
        except ProcessLookupError:
            pass
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)

    def stop(self, name: str) -> None:
        """SIGINT first (rosbag closes its bag on it), then SIGKILL."""
        p = self.procs.get(name)
        if p is None:
            return
        try:
            os.killpg(p.pid, signal.SIGINT)
            p.wait(timeout=15)
            self.procs.pop(name)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            self.kill(name)

    def close(self) -> None:
        for name in [n for n in self.procs if n != "master"] + (["master"] if "master" in self.procs else []):
            self.stop(name) if name.startswith("record") else self.kill(name, signal.SIGTERM)
