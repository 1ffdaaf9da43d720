"""A URDF robot in the 3D view: viser's ``ViserUrdf`` under a frame that turns the URDF's base so
that its shoulder axis is the scene's −y and places its shoulder at the scene's, just behind the
limb (``ROBOT_DEPTH``)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import viser

from rehab_dashboard.dashboard.scene.geometry import ROBOT_DEPTH

__all__ = ["draw_urdf"]


def draw_urdf(scene: viser.SceneApi, name: str, model: Any) -> tuple[Any, tuple[int, int]]:
    """Draw ``model`` (:class:`~rehab_dashboard.library.urdf.ArmModel`) at node ``name``; returns
    the ``ViserUrdf`` and the indices of the model's two joints among its actuated joints."""
    from viser.extras import ViserUrdf
    from viser.transforms import SO3

    scene.add_frame(
        name,
        show_axes=False,
        wxyz=tuple(SO3.from_matrix(model.rotation).wxyz),
        position=(0.0, ROBOT_DEPTH, 0.0),
    )
    scene.add_frame(f"{name}/base", show_axes=False, position=tuple(-model.shoulder))
    target = SimpleNamespace(scene=scene)  # ViserUrdf only uses target.scene
    urdf = ViserUrdf(target, model.urdf, root_node_name=f"{name}/base")  # type: ignore[arg-type]
    names = list(urdf.get_actuated_joint_names())
    return urdf, (names.index(model.joints[0]), names.index(model.joints[1]))
