"""The 3D scene: links sized from the robot, poses from the motion, arcs, trail and spasm colour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.dashboard.scene.arm import ArmScene
from rehab_dashboard.dashboard.scene.geometry import (
    ARC_MAX_SWEEP,
    SHOULDER_HEIGHT,
    error_colour,
    motion_from_traces,
    torque_arc,
)
from rehab_dashboard.library.scenarios import scenario_config


def _angle(wxyz) -> float:
    """The rotation angle about −y of a joint quaternion."""
    w, _, y, _ = wxyz
    return -2.0 * math.atan2(y, w)


def test_links_are_sized_from_the_robot(server, warmed: Config) -> None:
    scene = ArmScene(server.scene, warmed.robot)
    assert scene.links[0].dimensions[0] == pytest.approx(warmed.robot.l1)
    assert scene.j2.position[0] == pytest.approx(warmed.robot.l1)
    longer = warmed.with_overrides({"robot.l1": 0.7}).robot
    scene.set_robot(longer)
    assert scene.links[0].dimensions[0] == pytest.approx(0.7)
    assert scene.links[0].position[0] == pytest.approx(0.35)
    assert scene.j2.position[0] == pytest.approx(0.7)
    assert scene.upper.height == pytest.approx(0.7)


def test_show_time_poses_arm_and_ghost(server, warmed: Config) -> None:
    result = run_session(warmed)
    trace = result.ilic.iterations[2].trace
    other = result.impedance.iterations[2].trace
    scene = ArmScene(server.scene, warmed.robot)
    scene.set_motion(motion_from_traces(trace, other, warmed, 3, spasm=False))
    assert scene.other_j1.visible
    for t in (0.1, 0.37, 0.8):
        scene.show_time(t)
        i = round(t / 0.001)
        assert _angle(scene.j1.wxyz) == pytest.approx(trace.q[i, 0], abs=1e-9)
        assert _angle(scene.j2.wxyz) == pytest.approx(trace.q[i, 1], abs=1e-9)
        assert _angle(scene.ghost_j1.wxyz) == pytest.approx(trace.qd[i, 0], abs=1e-9)
        assert _angle(scene.other_j2.wxyz) == pytest.approx(other.q[i, 1], abs=1e-9)
    # the hand is where forward kinematics puts it, in the vertical plane above the grid
    l1, l2 = warmed.robot.l1, warmed.robot.l2
    q1, q2 = scene.q
    x = l1 * math.cos(q1) + l2 * math.cos(q1 + q2)
    z = l1 * math.sin(q1) + l2 * math.sin(q1 + q2)
    assert scene.hand == pytest.approx((x, 0.0, SHOULDER_HEIGHT + z))
    # the trail grows with time and ends at the hand
    early = scene._trail(scene._hand, 100)
    late = scene._trail(scene._hand, 900)
    assert (
        np.linalg.norm(np.diff(late, axis=1), axis=-1).sum()
        > np.linalg.norm(np.diff(early, axis=1), axis=-1).sum()
    )


def test_spasm_turns_the_limb_red(server) -> None:
    cfg = scenario_config("recovering-patient")
    result = run_session(cfg)
    trace = result.ilic.iterations[7].trace
    scene = ArmScene(server.scene, cfg.robot)
    scene.set_motion(motion_from_traces(trace, None, cfg, 8, spasm=True))
    scene.show_time(0.1)
    assert scene.tint == 0.0 and not scene.spasm_label.visible
    scene.show_time(0.5)  # the middle of the 0.3–0.7 s window
    assert scene.tint == 1.0 and scene.spasm_label.visible
    assert scene.upper.color[0] > 200 and scene.upper.color[1] < 80


def test_torque_arc_sweeps_with_the_torque() -> None:
    centre = np.zeros(2)
    small = torque_arc(centre, 0.0, 0.5, 1.0, 0.1)
    large = torque_arc(centre, 0.0, 1.5, 1.0, 0.1)
    neg = torque_arc(centre, 0.0, -1.5, 1.0, 0.1)

    def sweep(arc):
        end = arc[-3, 1]
        return math.atan2(end[1], end[0]) % (2 * math.pi)

    assert sweep(small) == pytest.approx(0.25 * ARC_MAX_SWEEP, abs=1e-9)
    assert sweep(large) == pytest.approx(0.75 * ARC_MAX_SWEEP, abs=1e-9)
    assert sweep(neg) == pytest.approx(2 * math.pi - 0.75 * ARC_MAX_SWEEP, abs=1e-9)
    assert np.allclose(np.linalg.norm(small[:-2].reshape(-1, 2), axis=1), 0.1)


def test_error_colour_shows_sign_and_size() -> None:
    green = error_colour(0.0, 1.0)
    assert green[1] > green[0] and green[1] > green[2]
    too_little = error_colour(1.0, 1.0)
    too_much = error_colour(-1.0, 1.0)
    assert too_little[0] > 200 and too_little[2] < 80
    assert too_much[2] > 200 and too_much[0] < 80


@pytest.mark.parametrize("rpy", ["0 0 0", "0.3 -0.2 0.7"])
def test_a_robot_file_is_drawn_in_its_own_joint_angles_where_the_model_is(server, rpy) -> None:
    """The RRBot (links up at q = 0), mounted plain or turned: the drawn robot takes the file's
    angles q_file = s·(q − φ), and its elbow and hand frames land where the model's are in the
    plane of the 3D view (the base turned by the reading's rotation, the shoulder at the
    scene's)."""
    from pathlib import Path

    from rehab_dashboard.library.urdf import load_arm_model, urdf_values

    text = (Path(__file__).parent / "data" / "urdf" / "rrbot.urdf").read_bytes()
    old = b'<origin rpy="0 0 0" xyz="0 0 0"/>\n    <parent link="world"/>'
    text = text.replace(
        old, f'<origin rpy="{rpy}" xyz="0.2 -0.1 0.4"/>\n    <parent link="world"/>'.encode()
    )
    cfg = scenario_config("paper-variable-force").with_overrides(urdf_values(text))
    model = load_arm_model(text)
    scene = ArmScene(server.scene, cfg.robot)
    scene.set_urdf(model)
    trace = run_session(cfg.with_overrides({"session.iterations": 1})).ilic.iterations[0].trace
    scene.set_motion(motion_from_traces(trace, trace, cfg, 1, spasm=False))
    for t in (0.1, 0.6):
        scene.show_time(t)
        q = np.asarray(scene.q)
        expected = np.asarray(cfg.robot.joint_signs) * (q - np.asarray(cfg.robot.joint_offsets))
        names = list(scene.urdf.get_actuated_joint_names())
        drawn = [model.urdf.cfg[names.index(j)] for j in model.joints]
        assert drawn == pytest.approx(expected, abs=1e-12)
        for link, length in (("single_rrbot_link3", cfg.robot.l1),):
            pose = model.urdf.get_transform(link)
            p = model.rotation @ (pose[:3, 3] - model.shoulder)
            assert (p[0], p[2]) == pytest.approx(
                (length * math.cos(q[0]), length * math.sin(q[0])), abs=1e-9
            )
        hand = model.urdf.get_transform("single_rrbot_hokuyo_link")
        p = model.rotation @ (hand[:3, 3] - model.shoulder)
        x, z = scene.hand[0], scene.hand[2] - SHOULDER_HEIGHT
        assert (p[0], p[2]) == pytest.approx(
            (x, z), abs=1e-5
        )  # the hand is rounded onto the line by 1.1e-6 m
