"""A small test cell for the measurement-design tests: a 3-joint arm with primitive and mesh
collision geometry, a gripper finger that is not calibrated, a table and a wall."""

from __future__ import annotations

from pathlib import Path

import yaml

ARM_URDF = """<?xml version="1.0"?>
<robot name="arm3">
  <link name="world"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base_link"/>
    <origin xyz="0 0 0"/></joint>
  <link name="base_link">
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3.0" upper="3.0" effort="50" velocity="2"/></joint>
  <link name="link1">
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-1.8" upper="1.8" effort="50" velocity="2"/></joint>
  <link name="link2">
    <collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.08 0.08"/></geometry></collision>
  </link>
  <joint name="j3" type="revolute"><parent link="link2"/><child link="link3"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-2.6" upper="2.6" effort="50" velocity="2"/></joint>
  <link name="link3">
    <collision><origin xyz="0.15 0 0"/><geometry><mesh filename="MESH3"/></geometry></collision>
  </link>
  <joint name="flange" type="fixed"><parent link="link3"/><child link="tool"/>
    <origin xyz="0.3 0 0" rpy="0 1.5707963267948966 0"/></joint>
  <link name="tool">
    <collision><origin xyz="0 0 0.02"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="finger_joint" type="prismatic"><parent link="tool"/><child link="finger"/>
    <origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="5" velocity="0.1"/></joint>
  <link name="finger">
    <collision><geometry><box size="0.01 0.01 0.04"/></geometry></collision>
  </link>
</robot>
"""


def write_box_stl(path: Path, size: tuple[float, float, float]) -> None:
    """A box mesh written with trimesh."""
    import trimesh

    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box(extents=size).export(str(path))


def make_cell(root: Path, mesh_ref: str = "relative", **overrides) -> Path:
    """Write arm3.urdf (+ mesh) and cell.yaml under root; `overrides` replace top-level cell keys."""
    root.mkdir(parents=True, exist_ok=True)
    if mesh_ref == "package":
        urdf_dir = root / "arm3_description" / "urdf"
        write_box_stl(root / "arm3_description" / "meshes" / "link3.stl", (0.3, 0.06, 0.06))
        mesh = "package://arm3_description/meshes/link3.stl"
    else:
        urdf_dir = root
        write_box_stl(root / "meshes" / "link3.stl", (0.3, 0.06, 0.06))
        mesh = "meshes/link3.stl"
    urdf_dir.mkdir(parents=True, exist_ok=True)
    (urdf_dir / "arm3.urdf").write_text(ARM_URDF.replace("MESH3", mesh), encoding="utf-8")
    cell = {
        "name": "arm3",
        "robot": {"urdf": str((urdf_dir / "arm3.urdf").relative_to(root)), "base_link": "base_link",
                  "tool_link": "tool"},
        "joints": ["j1", "j2", "j3"],
        "markers": {"m1": [0.03, 0.0, 0.04], "m2": [-0.02, 0.03, 0.05], "m3": [0.0, -0.03, 0.06]},
        "obstacles": [
            {"name": "table", "shape": "box", "size": [2.0, 2.0, 0.05], "pose": {"xyz": [0, 0, -0.025]}},
            {"name": "wall", "shape": "box", "size": [0.1, 2.0, 2.0], "pose": {"xyz": [0.75, 0, 0.5]}},
        ],
        "sampling": {"per_joint": 5, "seed": 3},
        "tracker": {"pose": {"xyz": [2.0, 0.0, 0.8], "rpy": [0, -1.5707963267948966, 0]}},
    }
    for key, value in overrides.items():
        if value is None:
            cell.pop(key, None)
        else:
            cell[key] = value
    path = root / "cell.yaml"
    path.write_text(yaml.safe_dump(cell, sort_keys=False), encoding="utf-8")
    return path


def make_run(root: Path, **overrides) -> Path:
    """A cell under root/cell and `calib model` run in root/run."""
    from stages.model import run_model

    cell = make_cell(root / "cell", **overrides)
    run = root / "run"
    run_model(run, cell)
    return run


def cluttered_obstacles() -> list[dict]:
    """Six pillars around the arm3 and a shelf over the table: many straight moves collide."""
    import math

    pillars = [{"name": f"pillar{k}", "shape": "cylinder", "radius": 0.04, "length": 1.2,
                "pose": {"xyz": [round(0.45 * math.cos(a), 6), round(0.45 * math.sin(a), 6), 0.6]}}
               for k, a in enumerate(0.3 + k * math.pi / 3 for k in range(6))]
    return [{"name": "table", "shape": "box", "size": [2.0, 2.0, 0.05], "pose": {"xyz": [0, 0, -0.025]}},
            {"name": "shelf", "shape": "box", "size": [0.3, 0.6, 0.03], "pose": {"xyz": [-0.5, 0.0, 0.45]}}] + pillars
