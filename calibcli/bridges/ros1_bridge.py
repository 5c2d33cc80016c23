"""The ROS 1 bridge: calib's JSON-lines protocol served over a live ROS graph with rospy.

    calib measure RUN --driver ros        # starts this file under a Python that has rospy

The robot is any controller that takes trajectory_msgs/JointTrajectory on `measure.ros.command`
(or a control_msgs/FollowJointTrajectory action on `measure.ros.action`, when control_msgs is
installed) and publishes sensor_msgs/JointState; the tracker publishes PointStamped per marker, a
MarkerArray, or a rigid body (PoseStamped / TransformStamped / tf). Everything that judges a pose
is in ros_core / ros_tracker; this file only talks to rospy. Runs as a script under ROS's Python
(standard library + rospy only), so it needs none of calib's own dependencies.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Any, Dict, List, Optional, Tuple

try:
    from .ros_core import BridgeCore, Link, MarkerBuffer, serve
except ImportError:  # run as a script: this folder is sys.path[0]
    from ros_core import BridgeCore, Link, MarkerBuffer, serve  # type: ignore[no-redef]

NAME = "ros1_bridge"
JOINT_STATE = "sensor_msgs/JointState"
TRAJECTORY = "trajectory_msgs/JointTrajectory"


def _listing(pairs: List[Tuple[str, str]]) -> str:
    return ", ".join(f"{t} ({ty})" for t, ty in sorted(pairs)) or "none"


def subscribe_tracker(markers: MarkerBuffer, types: Dict[str, str]) -> List[Any]:
    """rospy subscribers feeding `markers` from its tracker topics (`types`: topic -> message type, as
    the master lists them). Also for other bridges that read the tracker from ROS 1 topics."""
    import roslib.message
    import rospy

    subs = []
    for topic in markers.tracker.roles:
        cls = roslib.message.get_message_class(types[topic])
        subs.append(rospy.Subscriber(topic, cls, lambda m, t=topic, ty=types[topic]: markers.add(t, ty, m),
                                     queue_size=200))
    return subs


class Ros1Link(Link):
    """rospy subscriptions feeding the core's buffers, and the trajectory publisher or action client."""

    def __init__(self) -> None:
        import rosgraph

        self.uri = rosgraph.get_master_uri()
        if not rosgraph.is_master_online():
            raise SystemExit(f"{NAME}: no ROS master at {self.uri} (ROS_MASTER_URI): start roscore or rosmaster "
                             "and the robot's nodes first")
        import rospy

        rospy.init_node("calib_bridge", anonymous=True, disable_signals=True)
        self.rospy = rospy
        self.master = rosgraph.Master(rospy.get_name())
        self.subs: List[Any] = []
        self.pub: Any = None
        self.action: Any = None

    # -- the graph -----------------------------------------------------------------------------------

    def _published(self) -> Dict[str, str]:
        return dict(self.master.getPublishedTopics(""))

    def _subscribed(self) -> List[str]:
        return [t for t, _nodes in self.master.getSystemState()[1]]

    def check_graph(self, core: BridgeCore) -> Optional[str]:
        """Wait for the topics (topic_timeout), check their types, subscribe and connect the command."""
        s = core.s
        assert s is not None
        wanted = {s.text["joint_states"]: "joint states"}
        wanted.update({t: r for t, r in s.tracker.roles.items()})
        deadline = time.monotonic() + s.topic_timeout
        pubs = self._published()
        while any(t not in pubs for t in wanted) and time.monotonic() < deadline:
            time.sleep(0.1)
            pubs = self._published()
        for topic, role in wanted.items():
            if topic not in pubs:
                return (f"no node publishes {topic} ({role}, measure.ros in the cell) on the ROS master {self.uri}; "
                        f"published topics: {_listing(list(pubs.items()))}")
        js = s.text["joint_states"]
        if pubs[js] != JOINT_STATE:
            return f"topic {js} carries {pubs[js]}, not {JOINT_STATE}"
        for topic in s.tracker.roles:
            why = s.tracker.check_type(topic, pubs[topic])
            if why:
                return why
        why = self._connect_command(core, deadline)
        if why:
            return why
        self._subscribe(core, pubs)
        return None

    def _connect_command(self, core: BridgeCore, deadline: float) -> Optional[str]:
        s = core.s
        assert s is not None
        if s.text["action"]:
            return self._connect_action(s.text["action"], deadline)
        from trajectory_msgs.msg import JointTrajectory

        topic = s.text["command"]
        types = dict(self.master.getTopicTypes())
        if topic in types and types[topic] != TRAJECTORY:
            return f"topic {topic} (command) carries {types[topic]}, not {TRAJECTORY}"
        self.pub = self.rospy.Publisher(topic, JointTrajectory, queue_size=10)
        while self.pub.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        if self.pub.get_num_connections() == 0:
            subs = sorted(set(self._subscribed()) - {topic})
            return (f"no node subscribes to {topic} (the {TRAJECTORY} command, measure.ros.command) on the ROS "
                    f"master {self.uri}; subscribed topics: {', '.join(subs) or 'none'}")
        return None

    def _connect_action(self, name: str, deadline: float) -> Optional[str]:
        try:
            import actionlib
            from control_msgs.msg import FollowJointTrajectoryAction
        except ImportError as exc:
            return (f"measure.ros.action needs actionlib and control_msgs ({exc}); install them or give "
                    "measure.ros.command, the controller's JointTrajectory topic")
        self.action = actionlib.SimpleActionClient(name, FollowJointTrajectoryAction)
        if not self.action.wait_for_server(self.rospy.Duration(max(0.1, deadline - time.monotonic()))):
            return f"no FollowJointTrajectory action server {name} on the ROS master {self.uri}"
        return None

    def _subscribe(self, core: BridgeCore, pubs: Dict[str, str]) -> None:
        from sensor_msgs.msg import JointState

        s, joints, markers = core.s, core.joints, core.markers
        assert s is not None and joints is not None and markers is not None
        self.subs.append(self.rospy.Subscriber(s.text["joint_states"], JointState,
                                               lambda m: joints.add(m.name, m.position), queue_size=200))
        self.subs.extend(subscribe_tracker(markers, pubs))

    # -- motions -------------------------------------------------------------------------------------

    def send(self, names: List[str], positions: List[float], duration: float) -> None:
        from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

        traj = JointTrajectory()
        traj.joint_names = list(names)
        point = JointTrajectoryPoint()
        point.positions = list(positions)
        point.velocities = [0.0] * len(positions)
        point.time_from_start = self.rospy.Duration.from_sec(duration)
        traj.points = [point]
        if self.action is not None:
            from control_msgs.msg import FollowJointTrajectoryGoal

            goal = FollowJointTrajectoryGoal()
            goal.trajectory = traj
            self.action.send_goal(goal)
        else:
            self.pub.publish(traj)

    def refused(self) -> Optional[Tuple[str, str]]:
        if self.action is None:
            return None
        from actionlib_msgs.msg import GoalStatus

        state = self.action.get_state()
        if state in (GoalStatus.REJECTED, GoalStatus.ABORTED):
            result = self.action.get_result()
            code = getattr(result, "error_code", "?")
            text = getattr(result, "error_string", "") or self.action.get_goal_status_text()
            return "unreachable", f"the controller {'rejected' if state == GoalStatus.REJECTED else 'aborted'} " \
                                  f"the trajectory (error_code {code}) {text}".strip()
        return None

    def alive(self) -> Optional[str]:
        try:
            self.master.getPid()
        except Exception as exc:  # noqa: BLE001 - any failure to reach the master means it is gone
            return (f"the ROS master {self.uri} does not answer ({exc.__class__.__name__}: {exc}); restart it and the "
                    "robot's nodes, then rerun the same calib measure to resume")
        return None

    def close(self) -> None:
        self.rospy.signal_shutdown("calib measure finished")


def main() -> int:
    """Keep stdout for the protocol only (rospy may print), then serve calib's requests."""
    proto = os.fdopen(os.dup(1), "w", buffering=1, encoding="utf-8")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    try:
        link = Ros1Link()
    except SystemExit as exc:
        sys.stderr.write(f"{exc}\n")
        return 2
    try:
        return serve(BridgeCore(link), NAME, sys.stdin, proto)
    finally:
        link.close()


if __name__ == "__main__":
    code = main()
    sys.stderr.flush()
    os._exit(code)  # rospy's threads must not hold the exit
