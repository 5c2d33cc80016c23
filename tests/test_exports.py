"""Round trips of every export format on the UR10e and Panda example cells: each file is loaded the
way its consumer loads it (ur_description's and franka_description's macros, a user's xacro, a
ros2_control transmission, static_transform_publisher), forward kinematics computed independently
of calib's chain (numpy with URDF's rpy written out here, xacro + Pinocchio, yourdfpy), and the
result compared with calib's prediction for the same joints at 1e-9 m."""

from __future__ import annotations

import shlex
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml
from core_fixtures import PANDA_CELL, cli, err_text, identify, random_poses, sim_run, ur10e_identified

from calibcli.calibrated import load_calibrated
from calibcli.run import load_context
from stages.export_urdf import run_export

TOL = 1e-9  # m


# ---------------------------------------------------------------- independent kinematics helpers
def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def urdf_origin(x, y, z, roll, pitch, yaw):
    """URDF's <origin>: R = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes), then the translation."""
    T = np.eye(4)
    T[:3, :3] = rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)
    T[:3, 3] = (x, y, z)
    return T


def turn_z(q):
    T = np.eye(4)
    T[:3, :3] = rot_z(q)
    return T


def quat_matrix(x, y, z, w):
    """Rotation of a unit quaternion (Hamilton, as tf2's)."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def urdf_joints(text):
    """name -> (type, parent, child, origin 4x4, axis) read from URDF text with the helpers above."""
    out = {}
    for el in ET.fromstring(text).findall("joint"):
        o = el.find("origin")
        xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
        rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
        ax = el.find("axis")
        axis = [float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()]
        out[el.get("name")] = (el.get("type"), el.find("parent").get("link"), el.find("child").get("link"),
                               urdf_origin(*xyz, *rpy), np.array(axis))
    return out


def chain_names(joints, base, tool):
    by_child = {c: n for n, (_, _, c, _, _) in joints.items()}
    names, link = [], tool
    while link != base:
        n = by_child[link]
        names.append(n)
        link = joints[n][1]
    return names[::-1]


def pinocchio_tool(urdf_text, base, tool, joint_names, Q):
    """base -> tool by Pinocchio from URDF text, joints by name (others at zero)."""
    import pinocchio as pin

    pm = pin.buildModelFromXML(urdf_text)
    data = pm.createData()
    fb, ft = pm.getFrameId(base), pm.getFrameId(tool)
    assert fb < pm.nframes and ft < pm.nframes
    out = []
    for q in Q:
        full = pin.neutral(pm)
        for name, v in zip(joint_names, q):
            jid = pm.getJointId(name)
            full[pm.idx_qs[jid]] = v
        pin.framesForwardKinematics(pm, data, full)
        out.append((data.oMf[fb].inverse() * data.oMf[ft]).homogeneous)
    return np.array(out)


def identified(run):
    """tracker -> base and marker points straight from identified.yaml."""
    doc = yaml.safe_load((run / "identified.yaml").read_text())
    return np.array(doc["tracker_to_base"]["matrix"]), np.array(list(doc["markers"].values()))


def markers_from(run, base_tool):
    """Marker positions in the tracker frame from base_link -> tool_link frames."""
    T_tb, m = identified(run)
    T = T_tb @ base_tool
    return np.einsum("nij,mj->nmi", T[:, :3, :3], m) + T[:, None, :3, 3]


def predictions(run, n=20, seed=5):
    ctx = load_context(run)
    Q = random_poses(ctx, n, seed)
    return ctx, Q, load_calibrated(ctx).markers(Q)


def xacro_urdf(text, folder):
    """Run the real xacro processor (as ROS does) on `text` written to folder/robot.urdf.xacro."""
    import xacro

    path = folder / "robot.urdf.xacro"
    path.write_text(text, encoding="utf-8")
    return xacro.process_file(str(path)).toxml()


# ---------------------------------------------------------------- the runs
@pytest.fixture(scope="module")
def ur10e(tmp_path_factory):
    return ur10e_identified(tmp_path_factory)


@pytest.fixture(scope="module")
def panda(tmp_path_factory):
    run = sim_run(tmp_path_factory.mktemp("export-panda") / "run", PANDA_CELL, poses=60)
    identify(run)
    return run


@pytest.fixture(params=["ur10e", "panda"])
def cell_run(request):
    return request.getfixturevalue(request.param)


@pytest.fixture(scope="module", params=["ur10e", "panda"])
def offsets_run(request, tmp_path_factory):
    """An offsets-only model (`calib identify --free offsets`) of each example cell."""
    from core_fixtures import UR10E_CELL

    cell = UR10E_CELL if request.param == "ur10e" else PANDA_CELL
    run = sim_run(tmp_path_factory.mktemp(f"offsets-{request.param}") / "run", cell, poses=40)
    identify(run, free=("offsets",))
    return run


def export(run, fmt, out=None, *extra):
    r = cli("export-urdf", run, "--format", fmt, *(["--out", out] if out else []), *extra)
    assert r.exit_code == 0, err_text(r)
    return r.stdout


# ---------------------------------------------------------------- urdf
@pytest.mark.parametrize("root", ["--tracker-root", "--robot-root"])
def test_urdf_round_trip(cell_run, tmp_path, root):
    """Pinocchio on the calibrated URDF: tracker -> marker links equal calib's predictions."""
    path = tmp_path / "calibrated.urdf"
    export(cell_run, "urdf", path, root)
    text = path.read_text()
    assert not ET.fromstring(text).findall("joint/calibration")  # offsets are in the origins
    ctx, Q, pred = predictions(cell_run)
    got = np.stack([pinocchio_tool(text, "tracker", m, ctx.model.joint_names, Q)[:, :3, 3]
                    for m in ctx.model.marker_names], axis=1)
    assert np.abs(got - pred).max() < TOL


# ---------------------------------------------------------------- ur_description
UR_KEYS = ["shoulder", "upper_arm", "forearm", "wrist_1", "wrist_2", "wrist_3"]


def test_ur_yaml_round_trip(ur10e):
    """ur_description's macro: origin of joint k from kinematics[key], then a turn about +z."""
    export(ur10e, "ur")
    kin = yaml.safe_load((ur10e / "ur_kinematics.yaml").read_text())["kinematics"]
    assert set(kin) == set(UR_KEYS) | {"hash"} and kin["hash"].startswith("calib_export_")
    ctx, Q, pred = predictions(ur10e)
    joints = urdf_joints(ctx.urdf.text)
    tail = chain_names(joints, "wrist_3_link", ctx.cell.tool_link)
    T_tail = np.eye(4)
    for n in tail:  # the description's own fixed joints after wrist_3, as the user's URDF has them
        T_tail = T_tail @ joints[n][3]
    frames = []
    for q in Q:
        T = np.eye(4)
        for key, qk in zip(UR_KEYS, q):
            e = kin[key]
            T = T @ urdf_origin(e["x"], e["y"], e["z"], e["roll"], e["pitch"], e["yaw"]) @ turn_z(qk)
        frames.append(T @ T_tail)
    assert np.abs(markers_from(ur10e, np.array(frames)) - pred).max() < TOL


UR_MACRO = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="ur">
  <!-- like ur_description's ur_common.xacro + ur_macro.xacro: six origins from kinematics: -->
  <xacro:property name="sec_kinematics" value="${{xacro.load_yaml('{file}')['kinematics']}}"/>
  <xacro:property name="kinematics_hash" value="${{sec_kinematics['hash']}}"/>
  <link name="base_link_inertia"/>
  {links}
  {joints}
</robot>
"""


def test_ur_yaml_through_xacro(ur10e, tmp_path):
    """The same file read by xacro's load_yaml, as ur_description's macro does, then Pinocchio's FK."""
    out = export(ur10e, "ur", tmp_path / "k.yaml")
    assert "does not match the robot's calibration" in out  # the hash policy is told
    links = ["shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"]
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
             "wrist_3_joint"]
    parents = ["base_link_inertia"] + links[:-1]
    joints = "\n  ".join(
        f'<joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/>'
        f'<origin xyz="${{sec_kinematics[\'{k}\'][\'x\']}} ${{sec_kinematics[\'{k}\'][\'y\']}} ${{sec_kinematics[\'{k}\'][\'z\']}}" '
        f'rpy="${{sec_kinematics[\'{k}\'][\'roll\']}} ${{sec_kinematics[\'{k}\'][\'pitch\']}} ${{sec_kinematics[\'{k}\'][\'yaw\']}}"/>'
        f'<axis xyz="0 0 1"/><limit lower="-6.3" upper="6.3" effort="1" velocity="1"/></joint>'
        for n, p, c, k in zip(names, parents, links, UR_KEYS))
    text = xacro_urdf(UR_MACRO.format(file=tmp_path / "k.yaml", links="".join(f'<link name="{x}"/>' for x in links),
                                      joints=joints), tmp_path)
    ctx, Q, pred = predictions(ur10e, n=10)
    frames = pinocchio_tool(text, "base_link_inertia", "wrist_3_link", names, Q)
    assert ctx.cell.tool_link == "flange" and np.allclose(ctx.urdf.joints["flange_joint"].origin, np.eye(4))
    assert np.abs(markers_from(ur10e, frames) - pred).max() < TOL


# ---------------------------------------------------------------- franka_description
FRANKA_ARM = """<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="panda">
  <!-- like franka_description's franka_arm.xacro with its franka-kinematics macro (utils.xacro) -->
  <xacro:macro name="franka-kinematics" params="config name">
    <xacro:property name="kinematics" value="${config[name]['kinematic']}" lazy_eval="false"/>
    <origin rpy="${kinematics.roll} ${kinematics.pitch} ${kinematics.yaw}"
            xyz="${kinematics.x} ${kinematics.y} ${kinematics.z}"/>
  </xacro:macro>
  <xacro:property name="kin" value="${xacro.load_yaml('FILE')}"/>
  <link name="link0"/><link name="link1"/><link name="link2"/><link name="link3"/><link name="link4"/>
  <link name="link5"/><link name="link6"/><link name="link7"/><link name="link8"/>
  JOINTS
  <joint name="joint8" type="fixed">
    <xacro:franka-kinematics name="joint8" config="${kin}"/>
    <parent link="link7"/><child link="link8"/>
  </joint>
</robot>
"""


def test_franka_yaml_round_trip(panda, tmp_path):
    export(panda, "franka", tmp_path / "kinematics.yaml")
    doc = yaml.safe_load((tmp_path / "kinematics.yaml").read_text())
    assert list(doc) == [f"joint{i}" for i in range(1, 9)]
    assert all(set(doc[k]["kinematic"]) == {"x", "y", "z", "roll", "pitch", "yaw"} for k in doc)
    joints = "\n  ".join(
        f'<joint name="joint{i}" type="revolute"><xacro:franka-kinematics name="joint{i}" config="${{kin}}"/>'
        f'<parent link="link{i - 1}"/><child link="link{i}"/><axis xyz="0 0 1"/>'
        f'<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>' for i in range(1, 8))
    text = xacro_urdf(FRANKA_ARM.replace("FILE", str(tmp_path / "kinematics.yaml")).replace("JOINTS", joints),
                      tmp_path)
    ctx, Q, pred = predictions(panda)
    assert ctx.cell.tool_link == "panda_link8"
    frames = pinocchio_tool(text, "link0", "link8", [f"joint{i}" for i in range(1, 8)], Q)
    assert np.abs(markers_from(panda, frames) - pred).max() < TOL


def test_vendor_formats_refuse_other_robots(ur10e, panda):
    r = cli("export-urdf", ur10e, "--format", "franka")
    assert r.exit_code == 1 and "joint1" in err_text(r) and "--format urdf or xacro" in err_text(r)
    r = cli("export-urdf", panda, "--format", "ur")
    assert r.exit_code == 1 and "shoulder_pan_joint" in err_text(r)
    assert not (panda / "ur_kinematics.yaml").exists()


# ---------------------------------------------------------------- xacro properties
def user_xacro(ctx, props_file, corrections: bool) -> str:
    """The cell's URDF as a user's xacro: every chain joint's origin from calib's properties."""
    from calibcli.exports.xacro import prefix

    root = ET.fromstring(ctx.urdf.text)
    chain = {pl.name for pl in ctx.model.placements[1:]}
    for el in root.findall("joint"):
        if el.get("name") not in chain:
            continue
        o = el.find("origin")
        if o is None:
            o = ET.SubElement(el, "origin")
        n = prefix(el.get("name"))
        if corrections:  # the xacro's own numbers + calib's corrections
            x, y, z = o.get("xyz", "0 0 0").split()
            r, p, w = o.get("rpy", "0 0 0").split()
            o.set("xyz", f"${{{x} + {n}_dx}} ${{{y} + {n}_dy}} ${{{z} + {n}_dz}}")
            o.set("rpy", f"${{{r} + {n}_droll}} ${{{p} + {n}_dpitch}} ${{{w} + {n}_dyaw}}")
        else:
            o.set("xyz", f"${{{n}_xyz}}")
            o.set("rpy", f"${{{n}_rpy}}")
    root.set("xmlns:xacro", "http://www.ros.org/wiki/xacro")
    inc = ET.Element("xacro:include", {"filename": str(props_file)})
    root.insert(0, inc)
    return ET.tostring(root, encoding="unicode")


@pytest.mark.parametrize("corrections", [False, True], ids=["origins", "corrections"])
def test_xacro_properties_round_trip(cell_run, tmp_path, corrections):
    props = tmp_path / "calibration.xacro"
    export(cell_run, "xacro", props)
    ctx, Q, pred = predictions(cell_run)
    text = xacro_urdf(user_xacro(ctx, props, corrections), tmp_path)
    frames = pinocchio_tool(text, ctx.cell.base_link, ctx.cell.tool_link, ctx.model.joint_names, Q)
    assert np.abs(markers_from(cell_run, frames) - pred).max() < TOL


def test_xacro_tracker_properties(cell_run, tmp_path):
    """calib_tracker_xyz/rpy put the tracker above the robot's root, as the calibrated URDF does."""
    props = tmp_path / "calibration.xacro"
    export(cell_run, "xacro", props)
    values = {e.get("name"): e.get("value") for e in ET.parse(props).getroot()}
    xyz = [float(v) for v in values["calib_tracker_xyz"].split()]
    rpy = [float(v) for v in values["calib_tracker_rpy"].split()]
    T_tb, _ = identified(cell_run)
    ctx = load_context(cell_run)
    joints = urdf_joints(ctx.urdf.text)
    roots = [link.get("name") for link in ET.fromstring(ctx.urdf.text).findall("link")
             if link.get("name") not in {c for _, _, c, _, _ in joints.values()}]
    T_root_base = np.eye(4)
    for n in chain_names(joints, roots[0], ctx.cell.base_link):
        T_root_base = T_root_base @ joints[n][3]
    np.testing.assert_allclose(urdf_origin(*xyz, *rpy) @ T_root_base, T_tb, atol=1e-12)


# ---------------------------------------------------------------- ros2_control offsets
def test_ros2_control_offsets_round_trip(offsets_run, tmp_path):
    """SimpleTransmission: joint = actuator / reduction + offset, applied to the nominal URDF."""
    path = tmp_path / "offsets.xacro"
    export(offsets_run, "ros2_control", path)
    ns = {"xacro": "http://www.ros.org/wiki/xacro"}
    macro = ET.parse(path).getroot().find("xacro:macro", ns)
    trans = {}
    for t in macro.findall("transmission"):
        assert t.find("plugin").text == "transmission_interface/SimpleTransmission"
        j = t.find("joint")
        trans[j.get("name")] = (float(j.find("mechanical_reduction").text), float(j.find("offset").text))
    ctx, Q, pred = predictions(offsets_run)
    assert set(trans) == set(ctx.model.joint_names)
    assert any(abs(off) > 1e-5 for _, off in trans.values())  # the offsets are not all zero
    joint_q = np.array([[q[k] / trans[n][0] + trans[n][1] for k, n in enumerate(ctx.model.joint_names)] for q in Q])
    frames = pinocchio_tool(ctx.urdf.text, ctx.cell.base_link, ctx.cell.tool_link, ctx.model.joint_names, joint_q)
    assert np.abs(markers_from(offsets_run, frames) - pred).max() < TOL
    nominal = pinocchio_tool(ctx.urdf.text, ctx.cell.base_link, ctx.cell.tool_link, ctx.model.joint_names, Q)
    assert np.abs(markers_from(offsets_run, nominal) - pred).max() > 1e-4  # the offsets matter


def test_ros2_control_refuses_a_full_model(ur10e):
    r = cli("export-urdf", ur10e, "--format", "ros2_control")
    assert r.exit_code == 1 and "--free offsets" in err_text(r)
    assert not (ur10e / "ros2_control_offsets.xacro").exists()


# ---------------------------------------------------------------- static TF
def test_static_tf_round_trip(cell_run, tmp_path):
    """The TFMessage YAML and each static_transform_publisher command give the identified
    tracker -> root transform; with the robot's own FK from its root, calib's predictions."""
    path = tmp_path / "tf.yaml"
    printed = export(cell_run, "tf", path, "--tracker-frame", "mocap")
    msg = yaml.safe_load(path.read_text())
    (tf,) = msg["transforms"]
    ctx, Q, pred = predictions(cell_run)
    root = tf["child_frame_id"]
    assert tf["header"]["frame_id"] == "mocap"
    t, q = tf["transform"]["translation"], tf["transform"]["rotation"]
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = quat_matrix(q["x"], q["y"], q["z"], q["w"]), (t["x"], t["y"], t["z"])
    forms = [T]
    comments = [line[2:].strip() for line in path.read_text().splitlines() if line.startswith("#")]
    for line in comments:
        if "static_transform_publisher" not in line:
            continue
        words = shlex.split(line)
        args = words[words.index("static_transform_publisher") + 1:]
        if args[0].startswith("--"):  # ROS 2 named arguments
            a = dict(zip(args[::2], args[1::2]))
            assert a["--frame-id"] == "mocap" and a["--child-frame-id"] == root
            F = np.eye(4)
            F[:3, 3] = [float(a[k]) for k in ("--x", "--y", "--z")]
            F[:3, :3] = quat_matrix(*(float(a[k]) for k in ("--qx", "--qy", "--qz", "--qw"))) if "--qx" in a else \
                rot_z(float(a["--yaw"])) @ rot_y(float(a["--pitch"])) @ rot_x(float(a["--roll"]))
        else:  # ROS 1: x y z qx qy qz qw frame child
            assert args[7:] == ["mocap", root]
            F = np.eye(4)
            F[:3, 3] = [float(v) for v in args[:3]]
            F[:3, :3] = quat_matrix(*(float(v) for v in args[3:7]))
        forms.append(F)
    assert len(forms) == 4 and "static_transform_publisher" in printed
    _, m = identified(cell_run)
    # root -> tool_link of the calibrated URDF (robot-root export), then the static TF above it
    urdf = tmp_path / "robot.urdf"
    run_export(cell_run, urdf, tracker_root=False)
    for F in forms:
        chain = pinocchio_tool(urdf.read_text(), root, ctx.cell.tool_link, ctx.model.joint_names, Q)
        got = np.einsum("nij,mj->nmi", (F @ chain)[:, :3, :3], m) + (F @ chain)[:, None, :3, 3]
        assert np.abs(got - pred).max() < TOL


# ---------------------------------------------------------------- every format
FORMATS = ["urdf", "ur", "franka", "xacro", "tf"]


@pytest.mark.parametrize("fmt", FORMATS)
def test_exports_are_deterministic_and_carry_a_header(cell_run, tmp_path, fmt):
    vendor = {"ur": "ur10e-cell", "franka": "panda-cell"}
    if fmt in vendor and load_context(cell_run).cell.name != vendor[fmt]:
        pytest.skip("the other robot's vendor format (refused: test_vendor_formats_refuse_other_robots)")
    a, b = tmp_path / "a" / "file", tmp_path / "b" / "file"  # same name: the file may mention it
    export(cell_run, fmt, a)
    export(cell_run, fmt, b)
    assert a.read_bytes() == b.read_bytes()
    text = a.read_text()
    assert f"schema: calib/export-{fmt}" in text and "identified: {path:" in text
    assert "calibration rising" not in text.replace("never <calibration rising>", "")
    doc = yaml.safe_load((cell_run / "corrections.yaml").read_text())
    assert doc[("urdf" if fmt == "urdf" else "export")]["path"].endswith(b.name)


def test_compliance_is_left_out_and_predict_named(tmp_path):
    run = sim_run(tmp_path / "run", poses=40, compliance=4e-6)
    identify(run, model="geometric+compliance")
    out = export(run, "ur")
    assert "compliance was identified" in out and "geometric model only" in out and "calib predict" in out


def test_ur_tool_correction_is_printed_and_exact(tmp_path):
    """With the marker points held at the cell's values, identify corrects the fixed flange joint,
    which ur_description's file cannot hold: the export prints the transform, and the description
    with that transform between tool_link and the tool reproduces the predictions."""
    run = sim_run(tmp_path / "run", poses=60)
    identify(run, fix=("markers",))
    out = export(run, "ur")
    assert "cannot hold" in out
    line = next(s for s in out.splitlines() if s.strip().startswith("xyz="))
    xyz, rpy = ([float(v) for v in part.split('"')[1].split()] for part in line.split("rpy="))
    C = urdf_origin(*xyz, *rpy)
    assert np.linalg.norm(C[:3, 3]) > 1e-5  # a real correction
    kin = yaml.safe_load((run / "ur_kinematics.yaml").read_text())["kinematics"]
    ctx, Q, pred = predictions(run)
    frames = []
    for q in Q:
        T = np.eye(4)
        for key, qk in zip(UR_KEYS, q):
            e = kin[key]
            T = T @ urdf_origin(e["x"], e["y"], e["z"], e["roll"], e["pitch"], e["yaw"]) @ turn_z(qk)
        frames.append(T @ ctx.urdf.joints["flange_joint"].origin @ C)
    assert np.abs(markers_from(run, np.array(frames)) - pred).max() < TOL


FILL_TF = """
import sys, yaml, genpy.message, tf2_msgs.msg
msg = tf2_msgs.msg.TFMessage()
genpy.message.fill_message_args(msg, [yaml.safe_load(open(sys.argv[1]))])  # what `rostopic pub` does
t = msg.transforms[0]
print(t.header.frame_id, t.child_frame_id, *(repr(v) for v in (
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z,
    t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w)))
"""


def test_static_tf_yaml_is_a_tf_message_for_ros(ur10e, tmp_path):
    """ROS 1's own message code (Debian's tf2_msgs and genpy) fills a TFMessage from the file."""
    import subprocess

    from ros_graph import SYSTEM_PYTHON, require_ros1

    require_ros1()
    path = tmp_path / "tf.yaml"
    export(ur10e, "tf", path)
    res = subprocess.run([SYSTEM_PYTHON, "-c", FILL_TF, str(path)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    parent, child, *v = res.stdout.split()
    T = np.eye(4)
    T[:3, 3], T[:3, :3] = [float(x) for x in v[:3]], quat_matrix(*(float(x) for x in v[3:]))
    T_tb, _ = identified(ur10e)
    assert (parent, child) == ("tracker", "base_link")
    np.testing.assert_allclose(T, T_tb, atol=1e-12)  # the example URDF's root is base_link
