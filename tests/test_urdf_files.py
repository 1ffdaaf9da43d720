"""Real two-link URDF and xacro files (tests/data/urdf, origins in ORIGIN.md), read and checked
against MuJoCo's own reading of the same file: M(q), C(q, q̇)q̇ and G(q) in the file's joint
coordinates, through the mapping q = s·q_file + φ and g·cos β (design section 2a), and a
simulated session replayed in MuJoCo with the package's own torques.

MuJoCo is given the file with its shapes removed (meshes are not in tests/data, and shapes carry
no mass in URDF: ``inertiafromgeom="false"``), fixed links fused into their bodies, an undeclared
``world`` declared and Drake's XML namespace dropped. Where a file's inertia tensor is singular
(``iyy="0"``, or only iyy set), MuJoCo refuses it; the moments about axes perpendicular to the
joint axes are raised there, which no planar motion can feel (the bodies turn about the joint
axis only), so the file's dynamics are unchanged.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from lxml import etree

from rehab_dashboard import Config
from rehab_dashboard.core.dynamics import (
    coriolis_matrix,
    file_angles,
    gravity_vector,
    mass_matrix,
    robot_array,
)
from rehab_dashboard.library.urdf import read_description, urdf_values

DATA = Path(__file__).parent / "data" / "urdf"
RRBOT_XACRO = DATA / "rrbot_description" / "urdf" / "rrbot.xacro"

EXACT = [
    "rrbot.urdf",  # continuous joints, links up at q = 0, world mount, sensors fused on link 2
    "drake_acrobot.urdf",  # hanging, Drake namespace, undeclared world, hand as <frame>
    "dfki_double_pendulum.urdf",  # hanging, rounded rpy -3.1416 about the joint axis
    "jiminy_acrobot.urdf",  # rounded rpy 3.14159 on the first joint, hanging
    "cacto_reacher.urdf",  # vertical axes: a horizontal plane, no gravity in it
    "pyb_two_link_planar_pendulum.urdf",  # a fixed bob link between the moving joints
    "drake_periscope_two_link_arm.urdf",  # links along +y, iyy = 0
]
MOUNTS = ["0.3 0 0", "0 0.3 0", "0.3 -0.2 0.7", "1.5707963267948966 0 0"]
"""Rotations (rpy) given to rrbot.urdf's fixed joint under ``world``: a roll tilts the plane,
a pitch turns the arm in it, a general one does both; the last lays the plane flat."""


def mujoco_model(text: bytes) -> mujoco.MjModel:
    """MuJoCo's reading of a URDF text (see the module docstring for what is changed)."""
    root = etree.fromstring(text)
    for el in root.iter():
        if isinstance(el.tag, str) and el.tag.startswith("{"):
            el.tag = el.tag.split("}", 1)[1]
    etree.cleanup_namespaces(root)
    for el in [
        *root.findall("link/visual"),
        *root.findall("link/collision"),
        *root.findall("frame"),
    ]:
        el.getparent().remove(el)
    declared = {link.get("name") for link in root.findall("link")}
    for parent in root.findall("joint/parent"):
        if parent.get("link") not in declared:
            etree.SubElement(root, "link", name=parent.get("link"))
            declared.add(parent.get("link"))
    for inertia in root.iter("inertia"):
        moments = [float(inertia.get(k, "0")) for k in ("ixx", "iyy", "izz")]
        if min(moments) <= 0 and max(moments) > 0:
            for k in ("ixx", "iyy", "izz"):
                inertia.set(k, repr(max(float(inertia.get(k, "0")), max(moments))))
    extra = etree.SubElement(root, "mujoco")
    etree.SubElement(
        extra, "compiler", discardvisual="true", fusestatic="true", inertiafromgeom="false"
    )
    model = mujoco.MjModel.from_xml_string(etree.tostring(root).decode())
    model.dof_damping[:] = 0.0  # the model has no joint damping or friction (a warning says so)
    model.dof_frictionloss[:] = 0.0
    model.dof_armature[:] = 0.0
    return model


def mounted(rpy: str) -> bytes:
    text = (DATA / "rrbot.urdf").read_bytes()
    old = b'<origin rpy="0 0 0" xyz="0 0 0"/>\n    <parent link="world"/>'
    assert old in text
    return text.replace(
        old, f'<origin rpy="{rpy}" xyz="0.2 -0.1 0.4"/>\n    <parent link="world"/>'.encode()
    )


def cases() -> list[tuple[str, bytes]]:
    out = [(name, (DATA / name).read_bytes()) for name in EXACT]
    out.append(("rrbot.xacro", read_description(RRBOT_XACRO)))
    out += [(f"rrbot.urdf mounted rpy={rpy}", mounted(rpy)) for rpy in MOUNTS]
    return out


def worst_difference(text: bytes, seed: int = 3) -> tuple[float, float, float, Config]:
    """max |difference| of M, C q̇ and G between the package and MuJoCo over 20 random states."""
    cfg = Config().with_overrides(urdf_values(text))
    p = robot_array(cfg.robot)
    signs = np.asarray(cfg.robot.joint_signs)
    offsets = np.asarray(cfg.robot.joint_offsets)
    model = mujoco_model(text)
    assert model.nv == 2
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    full = np.zeros((2, 2))
    worst = [0.0, 0.0, 0.0]
    for _ in range(20):
        qf, vf = rng.uniform(-math.pi, math.pi, 2), rng.uniform(-5.0, 5.0, 2)
        q, v = signs * qf + offsets, signs * vf
        assert np.allclose(file_angles(q, signs, offsets), qf, atol=1e-12)
        data.qpos[:], data.qvel[:] = qf, 0.0
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        g_file = data.qfrc_bias.copy()
        data.qvel[:] = vf
        mujoco.mj_forward(model, data)
        c_file = data.qfrc_bias - g_file
        m_ours = signs[:, None] * mass_matrix(q, p) * signs[None, :]
        worst[0] = max(worst[0], float(np.max(np.abs(m_ours - full))))
        worst[1] = max(
            worst[1], float(np.max(np.abs(signs * (coriolis_matrix(q, v, p) @ v) - c_file)))
        )
        worst[2] = max(worst[2], float(np.max(np.abs(signs * gravity_vector(q, p) - g_file))))
    return worst[0], worst[1], worst[2], cfg


@pytest.mark.parametrize(("name", "text"), cases(), ids=[c[0] for c in cases()])
def test_mass_coriolis_and_gravity_equal_mujocos(name: str, text: bytes) -> None:
    dm, dc, dg, _ = worst_difference(text)
    assert max(dm, dc, dg) < 1e-9, (name, dm, dc, dg)


def test_the_mount_tilts_the_plane_and_turns_the_arm() -> None:
    """A roll of the world joint about x (the axes are y) tilts the plane by it; a pitch about y
    turns link 1 in the plane (about the axis, so φ1 grows by it); vertical axes leave no gravity
    in it."""
    roll = Config().with_overrides(urdf_values(mounted("0.3 0 0"))).robot
    pitch = Config().with_overrides(urdf_values(mounted("0 0.3 0"))).robot
    flat = Config().with_overrides(urdf_values(mounted("1.5707963267948966 0 0"))).robot
    plain = Config().with_overrides(urdf_values((DATA / "rrbot.urdf").read_bytes())).robot
    assert roll.gravity_tilt == pytest.approx(0.3, abs=1e-12)
    assert pitch.gravity_tilt == pytest.approx(0.0, abs=1e-12)
    assert pitch.joint_offsets[0] == pytest.approx(plain.joint_offsets[0] + 0.3, abs=1e-12)
    assert robot_array(flat).g == pytest.approx(0.0, abs=1e-12)
    reacher = Config().with_overrides(urdf_values((DATA / "cacto_reacher.urdf").read_bytes()))
    assert (
        reacher.robot.gravity_tilt == pytest.approx(math.pi / 2)
        and robot_array(reacher.robot).g == 0.0
    )


@pytest.mark.parametrize(
    "name", ["erd_double_pendulum_continuous.urdf", "ksaiakshit_two_link_arm.urdf"]
)
def test_rounded_centres_of_mass_differ_by_what_the_warning_says(name: str, caplog) -> None:
    """A CAD centre of mass microns off link 1's line is taken as on it: G then differs from
    MuJoCo's by at most m1·g times the offset the warning line reports."""
    text = (DATA / name).read_bytes()
    with caplog.at_level("WARNING", logger="rehab_dashboard.library.urdf"):
        dm, dc, dg, cfg = worst_difference(text)
    line = next(r.getMessage() for r in caplog.records if "rounded" in r.getMessage())
    off = float(line.split("m off its line")[0].rsplit(": ", 1)[1])
    assert 0 < off <= 1e-5
    assert max(dm, dc) < 1e-9, (dm, dc)
    bound = cfg.robot.m1 * cfg.robot.g * off * 1.06  # the report rounds to 2 digits
    assert 1e-12 < dg <= bound, (dg, bound)


def test_xacro_arguments_are_passed(tmp_path: Path) -> None:
    from rehab_dashboard.core.config import ConfigError
    from rehab_dashboard.library.urdf import read_urdf

    text = RRBOT_XACRO.read_text(encoding="utf-8")
    arg = '<xacro:arg name="mass" default="1"/><xacro:property name="mass" value="$(arg mass)" />'
    text = text.replace('<xacro:property name="mass" value="1" />', arg)
    pkg = tmp_path / "rrbot_description" / "urdf"
    pkg.mkdir(parents=True)
    for f in RRBOT_XACRO.parent.iterdir():
        (pkg / f.name).write_bytes(f.read_bytes())
    (pkg / "arm.urdf.xacro").write_text(text, encoding="utf-8")
    assert read_urdf(pkg / "arm.urdf.xacro")["robot.m1"] == pytest.approx(1.0)
    values = read_urdf(pkg / "arm.urdf.xacro", "mass:=2.5")
    assert values["robot.m1"] == pytest.approx(2.5) and values["robot.xacro_args"] == "mass:=2.5"
    with pytest.raises(ConfigError, match=r"^robot.xacro_args: 'mass=2' is not NAME:=VALUE"):
        read_urdf(pkg / "arm.urdf.xacro", "mass=2")


def test_a_session_replayed_in_mujoco_follows_the_same_path() -> None:
    """The package's session on a tilted-mount RRBot; MuJoCo, from the same start, driven by the
    recorded torques (held over each 1 ms step) and the limb's force at every RK4 stage (the
    passive-force callback), stays on the package's path to 1e-9 rad."""
    from rehab_dashboard.core.limb import interaction_torque, limb_model, limb_state
    from rehab_dashboard.core.reference import desired_trajectory, target_profile
    from rehab_dashboard.core.simulation import run_session

    text = mounted("0.3 -0.2 0.7")
    overrides = urdf_values(text) | {
        "session.iterations": 1, "disturbance.amplitude": 0.0, "fuzzy.enabled": False,
        "limb.stiffness": 5.0, "robot.torque_max": None,
    }  # fmt: skip
    cfg = Config().with_overrides(overrides)
    trace = run_session(cfg, ("ilic",), parallel=False).runs["ilic"].iterations[0].trace
    signs, offsets = np.asarray(cfg.robot.joint_signs), np.asarray(cfg.robot.joint_offsets)
    limb = limb_model(cfg.limb, limb_state(cfg.limb, 1, 1))
    amplitude = cfg.exercise.amplitude

    model = mujoco_model(text)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.timestep = cfg.session.dt
    data = mujoco.MjData(model)

    def limb_force(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        q, v = signs * d.qpos + offsets, signs * d.qvel
        t = np.array([d.time])
        qd, qd_dot, _ = desired_trajectory(t)
        p, _ = target_profile(t, cfg.exercise.target)
        f = interaction_torque(q[0], v[0], q[1], v[1], qd[0, 0], qd[0, 1], qd_dot[0, 0],
                               qd_dot[0, 1], amplitude * p[0], 0.0, limb)  # fmt: skip
        d.qfrc_passive[:] += signs * np.asarray(f)

    data.qpos[:] = file_angles(trace.q[0], signs, offsets)
    data.qvel[:] = signs * trace.qdot[0]
    worst = 0.0
    mujoco.set_mjcb_passive(limb_force)
    try:
        for n in range(len(trace.t) - 1):
            data.qfrc_applied[:] = signs * trace.tau[n]
            mujoco.mj_step(model, data)
            q = signs * data.qpos + offsets
            worst = max(worst, float(np.max(np.abs(q - trace.q[n + 1]))))
    finally:
        mujoco.set_mjcb_passive(None)
    moved = float(np.ptp(trace.q[:, 0]))
    assert moved > 0.5, moved  # the arm really moved
    assert worst < 1e-9, worst
