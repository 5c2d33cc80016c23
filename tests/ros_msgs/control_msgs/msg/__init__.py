"""control_msgs/FollowJointTrajectory's action messages, generated at import with genpy from their
definition, as catkin generates them (Debian packages no control_msgs). On PYTHONPATH in the ROS 1
tests only, so that the bridge's FollowJointTrajectory client meets a real actionlib server."""

import actionlib_msgs.msg
import genpy.dynamic
import std_msgs.msg
import trajectory_msgs.msg

SEP = "=" * 80 + "\n"
PKG = "control_msgs"
OWN = {
    "FollowJointTrajectoryAction": "FollowJointTrajectoryActionGoal action_goal\n"
                                   "FollowJointTrajectoryActionResult action_result\n"
                                   "FollowJointTrajectoryActionFeedback action_feedback\n",
    "FollowJointTrajectoryActionGoal": "Header header\nactionlib_msgs/GoalID goal_id\nFollowJointTrajectoryGoal goal\n",
    "FollowJointTrajectoryActionResult": "Header header\nactionlib_msgs/GoalStatus status\n"
                                         "FollowJointTrajectoryResult result\n",
    "FollowJointTrajectoryActionFeedback": "Header header\nactionlib_msgs/GoalStatus status\n"
                                           "FollowJointTrajectoryFeedback feedback\n",
    "FollowJointTrajectoryGoal": "trajectory_msgs/JointTrajectory trajectory\nduration goal_time_tolerance\n",
    "FollowJointTrajectoryResult": "int32 error_code\nint32 SUCCESSFUL = 0\nint32 INVALID_GOAL = -1\n"
                                   "int32 INVALID_JOINTS = -2\nint32 OLD_HEADER_TIMESTAMP = -3\n"
                                   "int32 PATH_TOLERANCE_VIOLATED = -4\nint32 GOAL_TOLERANCE_VIOLATED = -5\n"
                                   "string error_string\n",
    "FollowJointTrajectoryFeedback": "Header header\nstring[] joint_names\n"
                                     "trajectory_msgs/JointTrajectoryPoint desired\n"
                                     "trajectory_msgs/JointTrajectoryPoint actual\n"
                                     "trajectory_msgs/JointTrajectoryPoint error\n",
}


def _sections() -> str:
    """Every definition the action needs, each once, in genpy's concatenated form."""
    seen, out = set(), []
    for name, text in OWN.items():
        if name != "FollowJointTrajectoryAction":
            out.append(f"MSG: {PKG}/{name}\n{text}")
    for cls in (std_msgs.msg.Header, actionlib_msgs.msg.GoalID, actionlib_msgs.msg.GoalStatus,
                trajectory_msgs.msg.JointTrajectory, trajectory_msgs.msg.JointTrajectoryPoint):
        blocks = cls._full_text.split(SEP)
        for k, block in enumerate(blocks):
            typ = cls._type if k == 0 else block.split("\n", 1)[0][len("MSG: "):].strip()
            if typ not in seen:
                seen.add(typ)
                out.append(block if k else f"MSG: {typ}\n{block}")
    return OWN["FollowJointTrajectoryAction"] + "".join(SEP + s.rstrip("\n") + "\n" for s in out)


_classes = genpy.dynamic.generate_dynamic(f"{PKG}/FollowJointTrajectoryAction", _sections())
globals().update({name: _classes[f"{PKG}/{name}"] for name in OWN})
