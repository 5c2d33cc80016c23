"""ROS message fields -> numbers: stamps, points and poses of the geometry_msgs types a tracker publishes."""

from __future__ import annotations

from typing import Any

import numpy as np


def stamp(msg: Any, t_bag: int, use_header: bool) -> float:
    """Message time [s]: its header stamp, else (zero stamp or stamps: bag) its record time."""
    if use_header:
        header = getattr(msg, "header", None)
        st = getattr(header, "stamp", None)
        if st is not None:
            sec = getattr(st, "sec", None)
            sec = getattr(st, "secs", 0) if sec is None else sec
            ns = getattr(st, "nanosec", None)
            ns = getattr(st, "nsecs", 0) if ns is None else ns
            if sec or ns:
                return float(sec) + float(ns) * 1e-9
    return t_bag * 1e-9


def quat_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Rotation matrix of a (not necessarily unit) quaternion."""
    n = np.sqrt(x * x + y * y + z * z + w * w)
    if not n > 0:
        return np.full((3, 3), np.nan)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def xyz(v: Any) -> list[float]:
    return [float(v.x), float(v.y), float(v.z)]


def point_of(msg: Any, msgtype: str) -> list[float]:
    """The point carried by a PointStamped / PoseStamped / TransformStamped / Vector3Stamped."""
    if msgtype.endswith("PointStamped"):
        return xyz(msg.point)
    if msgtype.endswith("PoseStamped"):
        return xyz(msg.pose.position)
    if msgtype.endswith("TransformStamped"):
        return xyz(msg.transform.translation)
    return xyz(msg.vector)


def pose_of(msg: Any, msgtype: str) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) of a PoseStamped / PoseWithCovarianceStamped / TransformStamped."""
    if msgtype.endswith("TransformStamped"):
        t, q = msg.transform.translation, msg.transform.rotation
    elif msgtype.endswith("PoseWithCovarianceStamped"):
        t, q = msg.pose.pose.position, msg.pose.pose.orientation
    else:
        t, q = msg.pose.position, msg.pose.orientation
    return quat_matrix(q.x, q.y, q.z, q.w), np.array(xyz(t))

