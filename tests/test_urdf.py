"""The arm as URDF: values read with yourdfpy, checked against MuJoCo's own reading of the file."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from rehab_dashboard import Config
from rehab_dashboard.core.dynamics import gravity_vector, mass_matrix, robot_array
from rehab_dashboard.library.loaders import expand_file_keys
from rehab_dashboard.library.urdf import DEFAULT_URDF, UrdfError, read_urdf, urdf_values

ROOT = Path(__file__).resolve().parents[1]
SECOND_HAND = (
    '<joint name="x" type="fixed"><parent link="fore"/><child link="y"/>'
    '<origin xyz="0.1 0 0"/></joint><link name="y"/>'
)


def arm_urdf(
    *,
    m=(1.3, 0.7),
    l1=0.42,
    l2=0.37,
    com=((0.17, 0.013), (0.21, -0.02)),
    principal=((0.004, 0.031, 0.029), (0.003, 0.018, 0.017)),
    rpy=((0.5, 0.35, -0.2), (-0.7, 0.1, 0.4)),
    axes=("0 -1 0", "0 -1 0"),
    elbow_origin=None,
    types=("revolute", "revolute"),
    hand_mass=None,
    drop_inertial=None,
    extra="",
) -> str:
    """A two-link arm; ``com[i] = (along the link, along the axis)``; ``rpy`` turns the inertial
    frame so that the inertia about the joint axis (y) mixes all three principal moments.
    """

    def inertial(i: int) -> str:
        if drop_inertial == i:
            return ""
        ixx, iyy, izz = principal[i]
        along, out = com[i]
        r, p, y = rpy[i]
        return (
            f'<inertial><origin xyz="{along} {out} 0" rpy="{r} {p} {y}"/><mass value="{m[i]}"/>'
            f'<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>'
        )

    hand = (
        f'<inertial><mass value="{hand_mass}"/>'
        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'
        if hand_mass
        else ""
    )
    elbow = elbow_origin or f"{l1} 0.03 0"
    return f"""<?xml version="1.0"?>
<robot name="test_arm">
  <link name="base"/>
  <joint name="shoulder" type="{types[0]}">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0.1 0 0.8" rpy="0 0 0"/><axis xyz="{axes[0]}"/>
    <limit lower="-10" upper="10" effort="100" velocity="100"/>
  </joint>
  <link name="upper">{inertial(0)}</link>
  <joint name="elbow" type="{types[1]}">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="{elbow}" rpy="0 0 0"/><axis xyz="{axes[1]}"/>
    <limit lower="-10" upper="10" effort="100" velocity="100"/>
  </joint>
  <link name="fore">{inertial(1)}</link>
  <joint name="wrist" type="fixed">
    <parent link="fore"/><child link="hand"/><origin xyz="{l2} 0 0"/>
  </joint>
  <link name="hand">{hand}</link>
  {extra}
</robot>
"""


def test_the_shipped_arm_is_the_papers() -> None:
    values = read_urdf(DEFAULT_URDF)
    cfg = Config().with_overrides(values)
    default = Config()
    for key in ("m1", "m2", "l1", "l2", "lc1", "lc2", "I1", "I2"):
        assert cfg.get(f"robot.{key}") == pytest.approx(default.get(f"robot.{key}"), abs=1e-12)
    assert Path(cfg.robot.urdf) == DEFAULT_URDF.resolve()


def test_mass_matrix_and_gravity_equal_mujocos(tmp_path: Path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(arm_urdf(), encoding="utf-8")
    cfg = Config().with_overrides(expand_file_keys({"robot.urdf": str(path)}))
    assert cfg.robot.m1 == pytest.approx(1.3) and cfg.robot.l2 == pytest.approx(0.37)
    p = robot_array(cfg.robot)

    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    assert model.nv == 2
    assert model.opt.gravity[2] == pytest.approx(-cfg.robot.g)
    rng = np.random.default_rng(7)
    full = np.zeros((2, 2))
    worst_m = worst_g = 0.0
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, 2)
        data.qpos[:] = q
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        worst_m = max(worst_m, float(np.max(np.abs(mass_matrix(q, p) - full))))
        worst_g = max(worst_g, float(np.max(np.abs(gravity_vector(q, p) - data.qfrc_bias))))
    assert worst_m < 1e-9, worst_m
    assert worst_g < 1e-9, worst_g


@pytest.mark.parametrize(
    ("kwargs", "reason"),
    [
        ({"types": ("revolute", "prismatic")}, "joint 'elbow' is prismatic"),
        (
            {"axes": ("0 -1 0", "0 0 1")},
            "the axes of 'shoulder' and 'elbow' are 1.57 rad from parallel",
        ),
        ({"axes": ("0 -1 0", "0 -1 0.01")}, "are 0.01 rad from parallel"),
        ({"drop_inertial": 1}, "link 'fore' (with what is fixed to it) has no mass"),
        ({"m": (1.0, -2.0)}, "link 'fore' has mass -2 kg"),
        ({"principal": ((0.004, -0.031, 0.029), (0.003, 0.018, 0.017))}, "negative inertia"),
    ],
)
def test_refusals_say_what_is_wrong(kwargs: dict, reason: str) -> None:
    with pytest.raises(UrdfError) as err:
        urdf_values(arm_urdf(**kwargs).encode(), source="bad.urdf")
    msg = str(err.value)
    assert reason in msg and msg.startswith("robot.urdf: bad.urdf: ") and "\n" not in msg


@pytest.mark.parametrize(
    "kwargs",
    [
        {"types": ("continuous", "continuous")},  # a revolute joint without limits
        {"axes": ("0 -1 0", "0 1 0")},  # the elbow turns the other way: s2 = -1
        {"axes": ("0 1 0", "0 1 0")},  # the arm seen from its other side
        {"axes": ("0 0 1", "0 0 1"), "com": ((0.17, 0), (0.21, 0)), "elbow_origin": "0.42 0 0"},
        {"hand_mass": 0.5},  # a hand with mass belongs to link 2's body
        {"extra": SECOND_HAND},  # two frames on link 2: the farther one is the hand
        {"axes": ("0 -1 0", "0 -1 0.00005")},  # 5e-5 rad from parallel: taken as parallel
    ],
)
def test_arms_once_refused_are_read_as_mujoco_reads_them(kwargs: dict) -> None:
    from test_urdf_files import worst_difference

    text = arm_urdf(**kwargs).encode()
    dm, dc, dg, _ = worst_difference(text)
    bound = 1e-9 if "0.00005" not in str(kwargs) else 1e-3
    assert max(dm, dc, dg) < bound, (kwargs, dm, dc, dg)


def test_the_hand_and_the_elbow_sense_are_read() -> None:
    values = urdf_values(arm_urdf(axes=("0 -1 0", "0 1 0"), hand_mass=0.5).encode())
    assert values["robot.joint_signs"] == (1.0, -1.0)
    assert values["robot.m2"] == pytest.approx(0.7 + 0.5)
    assert values["robot.l2"] == pytest.approx(0.37)
    flat = arm_urdf(axes=("0 0 1", "0 0 1"), com=((0.17, 0), (0.21, 0)), elbow_origin="0.42 0 0")
    flat = urdf_values(flat.encode())
    assert flat["robot.gravity_tilt"] == pytest.approx(math.pi / 2)


def test_rounding_is_reported_in_one_warning_line(caplog) -> None:
    text = arm_urdf(axes=("0 -1 0", "0 -1 0.00005")).encode()
    with caplog.at_level("WARNING", logger="rehab_dashboard.library.urdf"):
        urdf_values(text, source="arm.urdf")
    lines = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert lines == [
        "robot.urdf: arm.urdf: rounded or ignored: the axes of 'shoulder' and 'elbow': 5e-05 rad "
        "from parallel, taken as parallel"
    ]


def test_centre_of_mass_off_the_link_is_refused() -> None:
    text = arm_urdf().replace('<origin xyz="0.17 0.013 0"', '<origin xyz="0.17 0.013 0.05"')
    with pytest.raises(UrdfError, match=r"'upper' is 0\.05 m off the line from joint 'shoulder'"):
        urdf_values(text.encode())


def test_three_revolute_joints_are_refused() -> None:
    extra = (
        '<joint name="wrist2" type="revolute"><parent link="hand"/><child link="z"/>'
        '<axis xyz="0 -1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        '<link name="z"/>'
    )
    with pytest.raises(UrdfError, match="3 revolute joints"):
        urdf_values(arm_urdf(extra=extra).encode())


@pytest.mark.parametrize(
    ("data", "reason"),
    [(b"<robot", "not well-formed XML"), (b"<sdf/>", "not <robot>")],
)
def test_files_that_are_not_urdf_are_refused(data: bytes, reason: str) -> None:
    with pytest.raises(UrdfError, match=reason):
        urdf_values(data)


def test_show_config_reports_the_values_from_the_urdf(tmp_path: Path) -> None:
    path = tmp_path / "arm.urdf"
    path.write_text(arm_urdf(m=(2.5, 0.9)), encoding="utf-8")
    args = ["simulate", "--show-config", "--json", "--set", f"robot.urdf={path}"]
    out = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", *args],
        capture_output=True, text=True, check=True, cwd=ROOT,
    )  # fmt: skip
    rows = {r["key"]: r["value"] for r in json.loads(out.stdout)}
    assert rows["robot.m1"] == pytest.approx(2.5) and rows["robot.m2"] == pytest.approx(0.9)
    assert rows["robot.urdf"] == str(path.resolve())
    bad = subprocess.run(
        [sys.executable, "-m", "rehab_dashboard", "simulate", "--set", "robot.urdf=/nonexistent"],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "rehab-dashboard: error: robot.urdf: file '/nonexistent': cannot read: No such file or "
        "directory"
    ]


def test_show_config_keeps_the_file_name_of_a_long_urdf_path(tmp_path, capsys) -> None:
    """A checkout or a file deep in folders: the table cuts the path's middle, not its end."""
    from rehab_dashboard.cli.main import main

    deep = tmp_path.joinpath(*["a-rather-long-folder-name"] * 6)
    deep.mkdir(parents=True)
    path = deep / "arm.urdf"
    path.write_text(DEFAULT_URDF.read_text(encoding="utf-8"), encoding="utf-8")
    assert main(["simulate", "--show-config", "--set", f"robot.urdf={path}"]) == 0
    row = next(r for r in capsys.readouterr().out.splitlines() if r.startswith("robot.urdf "))
    shown = row.split()[1]
    assert len(shown) == 40 and shown.startswith(str(path)[:13]) and "…" in shown
    assert shown.endswith("-long-folder-name/arm.urdf"), row
