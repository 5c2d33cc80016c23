"""`calib export-urdf`: the calibrated URDF (corrected joint origins, tracker root, marker links) + corrections.yaml."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from calibcli.artifacts import atomic_write_text, input_path, sha256_file, write_yaml
from calibcli.calibrated import CalibratedRobot, load_calibrated
from calibcli.errors import CalibError
from calibcli.run import CALIBRATED_URDF, CORRECTIONS, IDENTIFIED, MODEL, RunContext, load_context
from calibcli.se3 import exp6, inverse, matrix_to_rpy

TRACKER_LINK = "tracker"


@dataclass(frozen=True)
class ExportResult:
    urdf: Path
    corrections: Path
    doc: dict


def _set_origin(joint: ET.Element, T: np.ndarray) -> None:
    origin = joint.find("origin")
    if origin is None:
        origin = ET.SubElement(joint, "origin")
    origin.set("xyz", " ".join(repr(float(v)) for v in T[:3, 3]))
    origin.set("rpy", " ".join(repr(float(v)) for v in matrix_to_rpy(T[:3, :3])))


def _fixed_joint(name: str, parent: str, child: str, T: np.ndarray) -> ET.Element:
    j = ET.Element("joint", {"name": name, "type": "fixed"})
    ET.SubElement(j, "parent", {"link": parent})
    ET.SubElement(j, "child", {"link": child})
    _set_origin(j, T)
    return j


def root_to_base(ctx: RunContext) -> tuple[str, np.ndarray]:
    """The URDF's root link and base_link's pose in it (joints above base_link at zero)."""
    children = {j.child for j in ctx.urdf.joints.values()}
    roots = [link for link in ctx.urdf.links if link not in children]
    if len(roots) != 1:
        raise CalibError(f"the URDF has {len(roots)} root links ({', '.join(roots)}); it must be one tree",
                         ctx.urdf.path)
    T = np.eye(4)
    if roots[0] != ctx.cell.base_link:
        for j in ctx.urdf.chain(roots[0], ctx.cell.base_link):
            T = T @ j.origin
    return roots[0], T


def calibrated_urdf(robot: CalibratedRobot, tracker_root: bool = True) -> str:
    """The input URDF with corrected origins on the chain, a tracker link and one link per marker.

    With `tracker_root` the tracker is the root (marker positions come out in the tracker frame);
    otherwise the robot keeps its own root (gravity along its -z, as simulators and MoveIt expect)
    and the tracker hangs below it.
    """
    ctx, model, theta = robot.ctx, robot.model, robot.theta
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.fromstring(ctx.urdf.text, parser=parser)
    joints = {j.get("name"): j for j in root.findall("joint")}
    for k, pl in enumerate(model.placements[1:], start=1):
        _set_origin(joints[pl.name], pl.origin @ exp6(theta[6 * k: 6 * k + 6]))
    names = set(ctx.urdf.links) | set(joints)
    for new in [TRACKER_LINK, f"{TRACKER_LINK}_joint"] + [m for m in model.marker_names] + \
               [f"{m}_joint" for m in model.marker_names]:
        if new in names:
            raise CalibError(f"the URDF already has a link or joint named '{new}'; rename the marker "
                             "in the cell (markers and the tracker become links of the exported URDF)",
                             ctx.urdf.path)
    root_link, T_root_base = root_to_base(ctx)
    T_tracker_root = model.placements[0].origin @ exp6(theta[:6]) @ inverse(T_root_base)
    root.append(ET.Comment(" added by calib export-urdf: the tracker frame and the calibrated marker points "))
    root.append(ET.Element("link", {"name": TRACKER_LINK}))
    if tracker_root:
        root.append(_fixed_joint(f"{TRACKER_LINK}_joint", TRACKER_LINK, root_link, T_tracker_root))
    else:
        root.append(_fixed_joint(f"{TRACKER_LINK}_joint", root_link, TRACKER_LINK, inverse(T_tracker_root)))
    for j, m in enumerate(model.marker_names):
        T = np.eye(4)
        T[:3, 3] = model.marker_points(theta)[j]
        root.append(ET.Element("link", {"name": m}))
        root.append(_fixed_joint(f"{m}_joint", ctx.cell.tool_link, m, T))
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def corrections(robot: CalibratedRobot) -> dict:
    """Per-joint origin before and after, the 6-dof correction, and the joint offset."""
    model, theta = robot.model, robot.theta
    rows = []
    for k, pl in enumerate(model.placements[1:], start=1):
        d = theta[6 * k: 6 * k + 6]
        T = pl.origin @ exp6(d)
        entry = {"joint": pl.name, "type": pl.motion or "fixed",
                 "nominal": {"xyz": pl.origin[:3, 3], "rpy": matrix_to_rpy(pl.origin[:3, :3])},
                 "calibrated": {"xyz": T[:3, 3], "rpy": matrix_to_rpy(T[:3, :3])},
                 "delta": dict(zip(("tx", "ty", "tz", "rx", "ry", "rz"), (float(v) for v in d)))}
        if pl.motion is not None:
            ax = int(np.argmax(np.abs(pl.axis)))
            sign = float(np.sign(pl.axis[ax]))
            entry["offset"] = float(sign * d[3 + ax] if pl.motion == "revolute" else sign * d[ax])
            for term, sl in model.joint_blocks:  # the joint terms' values on this joint
                if term.name in robot.terms:
                    for p, v in zip(model.parameters[sl], theta[sl]):
                        if p.element == pl.name:
                            entry[p.group] = float(v)
        rows.append(entry)
    T = model.placements[0].origin
    outside = [t.name for t, _ in model.joint_blocks if t.name in robot.terms and not t.in_urdf]
    note = (f"{' and '.join(outside)} cannot be expressed in a URDF: the URDF holds the geometric "
            "calibration; `calib predict` applies the full model") if outside else ""
    return {"tracker_to_base": {"xyz": T[:3, 3], "rpy": matrix_to_rpy(T[:3, :3])},
            "markers": {m: model.marker_points(theta)[j] for j, m in enumerate(model.marker_names)},
            "joints": rows, "note": note}


def run_export(run: Path, out: Path | None = None, tracker_root: bool = True) -> ExportResult:
    """Write RUN/calibrated.urdf (or `out`) and RUN/corrections.yaml."""
    ctx = load_context(run)
    robot = load_calibrated(ctx)
    urdf_path = out or run / CALIBRATED_URDF
    atomic_write_text(urdf_path, calibrated_urdf(robot, tracker_root))
    doc = corrections(robot) | {"urdf": {"path": os.path.relpath(urdf_path, run), "sha256": sha256_file(urdf_path),
                                         "source": os.path.relpath(input_path(run / MODEL, ctx.doc, "urdf"), run)}}
    path = write_yaml(run / CORRECTIONS, "calib/corrections", doc, {"model": run / MODEL, "identified": run / IDENTIFIED})
    return ExportResult(urdf_path, path, doc)
