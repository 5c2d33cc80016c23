"""Example bridge for a ROS 2 robot driven by MoveIt (needs a ROS 2 installation with rclpy).

    source /opt/ros/humble/setup.bash
    calib measure RUN --driver exec --command \\
      "python3 -m calibcli.bridges.ros2_moveit_bridge --group arm --markers m1=/tracker/m1,m2=/tracker/m2"

move_to sends a MoveGroup action goal (joint constraints) to move_group; wait_settled waits until
/joint_states stays still; read_joints averages /joint_states; read_markers averages each
marker's geometry_msgs/PointStamped topic over --window seconds and reports its spread.
Adapt it to your cell (a MarkerArray, a rigid body, a vendor SDK instead of MoveIt ...): the
protocol on stdin/stdout is all calib sees. Logs go to stderr; stdout carries answers only.
calib never imports this module; it is started as a separate process.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
import time
from collections import deque
from typing import Any

PROTOCOL = 1


def log(*parts: Any) -> None:
    """A line on stderr (calib keeps it in RUN/measurements/<set>.bridge.log)."""
    print("ros2_bridge:", *parts, file=sys.stderr, flush=True)


class RosBridge:
    """An rclpy node: a MoveGroup action client, a joint-state buffer, one buffer per marker topic."""

    def __init__(self, args: argparse.Namespace):
        import rclpy
        from geometry_msgs.msg import PointStamped
        from moveit_msgs.action import MoveGroup
        from rclpy.action import ActionClient
        from rclpy.executors import MultiThreadedExecutor
        from rclpy.node import Node
        from sensor_msgs.msg import JointState

        rclpy.init()
        self.args = args
        self.node = Node("calib_bridge")
        self.lock = threading.Lock()
        self.joint_buf: deque[tuple[float, dict[str, float]]] = deque(maxlen=5000)
        self.marker_topics = dict(item.split("=", 1) for item in args.markers.split(",") if item)
        self.marker_buf: dict[str, deque[tuple[float, tuple[float, float, float]]]] = {
            m: deque(maxlen=5000) for m in self.marker_topics}
        self.joint_names: list[str] = []
        self.node.create_subscription(JointState, args.joint_states, self._on_joints, 50)
        for name, topic in self.marker_topics.items():
            self.node.create_subscription(PointStamped, topic, lambda msg, n=name: self._on_marker(n, msg), 50)
        self.move_group = ActionClient(self.node, MoveGroup, args.action)
        self.executor = MultiThreadedExecutor()
        self.executor.add_node(self.node)
        threading.Thread(target=self.executor.spin, daemon=True).start()

    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _on_joints(self, msg: Any) -> None:
        with self.lock:
            self.joint_buf.append((self.now(), dict(zip(msg.name, msg.position))))

    def _on_marker(self, name: str, msg: Any) -> None:
        p = msg.point
        with self.lock:
            self.marker_buf[name].append((self.now(), (p.x, p.y, p.z)))

    def _joint_samples(self, since: float) -> list[dict[str, float]]:
        with self.lock:
            return [q for t, q in self.joint_buf if t >= since]

    def move_to(self, q: dict[str, float], timeout: float) -> dict[str, Any]:
        """Plan and execute a joint-space motion with MoveIt; error 'unreachable' if it cannot."""
        from moveit_msgs.action import MoveGroup
        from moveit_msgs.msg import Constraints, JointConstraint, MoveItErrorCodes

        if not self.move_group.wait_for_server(timeout_sec=min(timeout, 10.0)):
            return {"ok": False, "error": "timeout", "message": f"no action server {self.args.action}"}
        goal = MoveGroup.Goal()
        req = goal.request
        req.group_name = self.args.group
        req.num_planning_attempts = 5
        req.allowed_planning_time = 5.0
        req.max_velocity_scaling_factor = self.args.velocity
        req.max_acceleration_scaling_factor = self.args.velocity
        c = Constraints()
        for name, value in q.items():
            jc = JointConstraint()
            jc.joint_name, jc.position = name, float(value)
            jc.tolerance_above = jc.tolerance_below = 1e-4
            jc.weight = 1.0
            c.joint_constraints.append(jc)
        req.goal_constraints.append(c)
        goal.planning_options.plan_only = False
        done = threading.Event()
        box: dict[str, Any] = {}

        def on_goal(fut: Any) -> None:
            handle = fut.result()
            if not handle.accepted:
                box["code"] = "rejected"
                done.set()
                return
            handle.get_result_async().add_done_callback(lambda r: (box.update(code=r.result().result.error_code.val),
                                                                   done.set()))

        self.move_group.send_goal_async(goal).add_done_callback(on_goal)
        if not done.wait(timeout):
            return {"ok": False, "error": "timeout", "message": f"motion not finished within {timeout} s"}
        code = box.get("code")
        if code == MoveItErrorCodes.SUCCESS:
            return {"ok": True}
        if code in (MoveItErrorCodes.PLANNING_FAILED, MoveItErrorCodes.NO_IK_SOLUTION,
                    MoveItErrorCodes.GOAL_IN_COLLISION, MoveItErrorCodes.INVALID_GOAL_CONSTRAINTS, "rejected"):
            return {"ok": False, "error": "unreachable", "message": f"MoveIt error code {code}"}
        if code == MoveItErrorCodes.TIMED_OUT:
            return {"ok": False, "error": "timeout", "message": "MoveIt timed out"}
        return {"ok": False, "error": "failed", "message": f"MoveIt error code {code}"}

    def wait_settled(self, timeout: float) -> dict[str, Any]:
        """Wait until every joint stays within --still for --settle seconds."""
        t_end = time.monotonic() + timeout
        while time.monotonic() < t_end:
            samples = self._joint_samples(self.now() - self.args.settle)
            if len(samples) >= 3:
                names = samples[-1].keys()
                spread = max(max(s.get(n, 0.0) for s in samples) - min(s.get(n, 0.0) for s in samples)
                             for n in names)
                if spread <= self.args.still:
                    time.sleep(self.args.dwell)
                    return {"ok": True}
            time.sleep(0.05)
        return {"ok": False, "error": "timeout", "message": f"joints still moving after {timeout} s"}

    def read_joints(self) -> dict[str, Any]:
        """Mean joint values over the last --window seconds."""
        samples = self._joint_samples(self.now() - self.args.window)
        if not samples:
            return {"ok": False, "error": "timeout", "message": f"no message on {self.args.joint_states}"}
        names = samples[-1].keys()
        return {"ok": True, "q": {n: sum(s[n] for s in samples if n in s) / sum(1 for s in samples if n in s)
                                  for n in names}, "time": self.now()}

    def read_markers(self) -> dict[str, Any]:
        """Each marker averaged over --window seconds after the call (null when never seen)."""
        t0 = self.now()
        time.sleep(self.args.window)
        markers: dict[str, Any] = {}
        std: dict[str, Any] = {}
        for name, buf in self.marker_buf.items():
            with self.lock:
                pts = [p for t, p in buf if t >= t0]
            if len(pts) < 3:
                markers[name], std[name] = None, None
                continue
            mean = [sum(p[i] for p in pts) / len(pts) for i in range(3)]
            var = sum((p[i] - mean[i]) ** 2 for p in pts for i in range(3)) / (3 * len(pts))
            markers[name], std[name] = mean, math.sqrt(var)
        return {"ok": True, "markers": markers, "std": std, "time": self.now()}

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown()


def main(argv: list[str] | None = None) -> int:
    """Serve calib's requests from stdin until it closes or a shutdown request comes."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--group", default="arm", help="MoveIt planning group")
    ap.add_argument("--action", default="/move_action", help="move_group's MoveGroup action")
    ap.add_argument("--joint-states", default="/joint_states")
    ap.add_argument("--markers", required=True, help="marker=topic,... (geometry_msgs/PointStamped topics)")
    ap.add_argument("--velocity", type=float, default=0.2, help="velocity and acceleration scaling")
    ap.add_argument("--still", type=float, default=1e-4, help="[rad] settled when joints stay within this")
    ap.add_argument("--settle", type=float, default=0.5, help="[s] ... for this long")
    ap.add_argument("--dwell", type=float, default=0.5, help="[s] extra wait for vibrations to die out")
    ap.add_argument("--window", type=float, default=1.0, help="[s] averaging window of the readings")
    args = ap.parse_args(argv)
    bridge = RosBridge(args)
    try:
        for line in sys.stdin:
            if not line.strip():
                continue
            req = json.loads(line)
            op = req.get("op")
            try:
                if op == "hello":
                    ans = {"ok": True, "protocol": PROTOCOL, "name": "ros2 moveit bridge"}
                elif op == "move_to":
                    ans = bridge.move_to(req["q"], float(req.get("timeout", 60.0)))
                elif op == "wait_settled":
                    ans = bridge.wait_settled(float(req.get("timeout", 10.0)))
                elif op == "read_joints":
                    ans = bridge.read_joints()
                elif op == "read_markers":
                    ans = bridge.read_markers()
                elif op == "shutdown":
                    ans = {"ok": True}
                else:
                    ans = {"ok": False, "error": "unknown_op", "message": str(op)}
            except Exception as exc:  # noqa: BLE001 - report, keep serving
                log("error in", op, repr(exc))
                ans = {"ok": False, "error": "failed", "message": repr(exc)}
            print(json.dumps({"id": req.get("id", 0)} | ans), flush=True)
            if op == "shutdown":
                break
    finally:
        bridge.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
