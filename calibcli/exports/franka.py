"""`--format franka`: franka_description's kinematics.yaml (robots/<type>/kinematics.yaml).

franka_description's arm macro (robots/common/franka_arm.xacro) builds joint1 ... joint7
(revolute about +z) and the fixed flange joint8 with its `franka-kinematics` macro
(robots/common/utils.xacro), which reads config[jointN]['kinematic'] and writes
    <origin rpy="${roll} ${pitch} ${yaw}" xyz="${x} ${y} ${z}"/>
rpy is URDF's: R = Rz(yaw) Ry(pitch) Rx(roll). The calibrated joint offsets are folded into the
origins: the robot's measured joint angles give the calibrated pose.
"""

from __future__ import annotations

from pathlib import Path

from .geometry import ExportOptions, Geometry, number, xyz_rpy
from .vendor import find_joints, tool_correction_notes, vendor_chain

KEYS = [f"joint{i}" for i in range(1, 9)]
AXES = ("x", "y", "z", "roll", "pitch", "yaw")


def kinematics(geo: Geometry) -> tuple[dict, list[str]]:
    """joint1 ... joint8, each {'kinematic': {x, y, z, roll, pitch, yaw}}, and notes."""
    names = find_joints(geo, KEYS, "franka_description")
    vc = vendor_chain(geo, KEYS, names, {names[-1]}, "franka_description")
    doc = {}
    for key, joint, T in vc.entries:
        xyz, rpy = xyz_rpy(T, joint.nominal_rpy)
        doc[key] = {"kinematic": dict(zip(AXES, [float(number(v)) for v in (*xyz, *rpy)]))}
    return doc, tool_correction_notes(vc, geo, "franka_description")


def write(geo: Geometry, out: Path, inputs: dict[str, Path], schema: str, opts: ExportOptions) -> list[str]:
    from .files import write_yaml_export

    doc, extra = kinematics(geo)
    notes = [
        "franka_description kinematics (joint1 ... joint8 origins, metres and radians), from calib's",
        f"identified model, relative to {geo.base_link}. Use it in place of the robot type's own file:",
        "  kinematics=\"${xacro.load_yaml('<this file>')}\" in the franka_robot macro call",
        "  (e.g. a copy of robots/fr3/fr3.urdf.xacro with that one argument changed).",
        "rpy is URDF's: R = Rz(yaw) Ry(pitch) Rx(roll). Joint offsets are folded into the origins.",
        *extra]
    write_yaml_export(out, schema, inputs, notes, doc)
    return extra
