"""Gravity torques on the calibrated joints, from the URDF's inertials (Pinocchio RNEA)."""

from __future__ import annotations

import numpy as np

from .pinocchio_q import configuration_map


def gravity_torques(urdf_text: str, base_link: str, tool_link: str, joint_names: list[str], Q: np.ndarray,
                    gravity_base: np.ndarray, tool_mass: float = 0.0,
                    tool_com: np.ndarray | None = None) -> np.ndarray:
    """Static torque [N m] (force [N] for prismatic) each joint holds at each configuration, (N, nj).

    `gravity_base` is the gravity vector in base_link's frame; the measurement tool adds a point
    mass `tool_mass` at `tool_com` (tool_link frame). Joints off the chain sit at neutral.
    """
    import pinocchio as pin

    model = pin.buildModelFromXML(urdf_text)
    data = model.createData()
    q0 = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q0)
    R_root_base = data.oMf[model.getFrameId(base_link)].rotation
    model.gravity.linear = R_root_base @ np.asarray(gravity_base, float)
    if tool_mass > 0:
        frame = model.frames[model.getFrameId(tool_link)]
        com = np.zeros(3) if tool_com is None else np.asarray(tool_com, float)
        payload = pin.Inertia(tool_mass, com, np.zeros((3, 3)))
        model.inertias[frame.parentJoint] = model.inertias[frame.parentJoint] + frame.placement.act(payload)
    data = model.createData()
    ids = [model.getJointId(n) for n in joint_names]
    full = configuration_map(model, joint_names)
    out = np.zeros((len(Q), len(joint_names)))
    for i, q in enumerate(np.atleast_2d(Q)):
        g = pin.computeGeneralizedGravity(model, data, full(q))
        out[i] = [g[model.joints[jid].idx_v] for jid in ids]
    return out
