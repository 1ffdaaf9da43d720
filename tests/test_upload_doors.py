"""The dashboard's upload doors, through a real server and a protocol-level client: every upload
is limited before viser buffers it (each button, any other input, and one client's open uploads
together), an abandoned transfer is dropped, and a URDF's meshes are read only from the folder
the person serving chose (an upload reads none)."""

from __future__ import annotations

import contextlib
import html
import os
import time
import uuid
from pathlib import Path
from typing import Any

import msgspec
import pytest
import trimesh
import viser
from conftest import wait_until
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect as connect_ws
from websockets.typing import Subprotocol

from rehab_dashboard.dashboard.server.access import MAX_MESSAGE_BYTES
from rehab_dashboard.dashboard.server.uploads import CLIENT_MAX_BYTES, DEFAULT_MAX_BYTES
from rehab_dashboard.library.urdf import load_arm_model
from rehab_dashboard.library.urdf_meshes import mesh_resolver

ARM = Path("assets/robot/arm.urdf").read_text(encoding="utf-8")
CYLINDER = '<geometry><cylinder radius="0.025" length="0.5"/></geometry>'


def start(handle: Any, size: int, parts: int = 1, name: str = "f.bin") -> dict[str, Any]:
    return {
        "type": "FileTransferStartUpload",
        "source_component_uuid": handle._impl.uuid,
        "transfer_uuid": str(uuid.uuid4()),
        "filename": name,
        "mime_type": "application/octet-stream",
        "part_count": parts,
        "size_bytes": size,
    }


def part(begun: dict[str, Any], index: int, content: bytes) -> dict[str, Any]:
    return {
        "type": "FileTransferPart",
        "source_component_uuid": begun["source_component_uuid"],
        "transfer_uuid": begun["transfer_uuid"],
        "part_index": index,
        "content": content,
    }


def states(session: Any) -> dict[str, Any]:
    return session.client.gui._current_file_upload_states


def status(session: Any) -> str:
    """The status line as a person reads it."""
    return html.unescape(session.gui.status_text)


def guard(session: Any) -> Any:
    return session.client.gui._rehab_upload_guard


def test_the_urdf_and_fis_buttons_refuse_a_large_file_before_any_part(connect) -> None:
    client, s = connect()
    g = s.gui
    for button, what in ((g.urdf_upload, "URDF"), (g.rules.fis_upload, ".fis file")):
        begun = start(button, 2 * 2**20, 2, name="big")
        client.send(begun)
        client.send(part(begun, 0, b"x" * 2**20))
        wait_until(lambda w=what: f"{w} 'big' is 2.0 MB; allowed: up to 1 MB" in status(s))
    time.sleep(0.2)
    assert states(s) == {}


def test_one_message_over_the_limit_closes_its_connection_and_no_other(connect, dashboard) -> None:
    """A message is limited before it is held (viser lets websockets take 50 MB in one)."""
    client, s = connect()
    begun = start(s.gui.urdf_upload, 600_000, 1, name="unknown")
    client.send(part(begun, 0, b"x" * 600_000))  # an upload's part (512 KB) passes
    time.sleep(0.5)
    assert client.close_code is None and s.client.client_id in dashboard.sessions
    protocol = [Subprotocol(f"viser-v{viser.__version__}")]
    with connect_ws(dashboard.ws_url, subprotocols=protocol, max_size=None) as ws:
        with contextlib.suppress(ConnectionClosed):  # the server may close while it is sent
            ws.send(msgspec.msgpack.encode(part(begun, 0, b"x" * MAX_MESSAGE_BYTES)))
        with pytest.raises(ConnectionClosed) as closed:
            while True:
                ws.recv(timeout=20)
    assert closed.value.rcvd is not None and closed.value.rcvd.code == 1009  # "message too big"
    time.sleep(0.5)
    assert client.close_code is None and s.client.client_id in dashboard.sessions


def test_an_input_that_is_not_an_upload_button_is_limited_too(connect) -> None:
    client, s = connect()
    begun = start(s.gui.player.speed, DEFAULT_MAX_BYTES + 1, 60)
    client.send(begun)
    wait_until(lambda: "allowed: up to 50 MB" in status(s))
    assert states(s) == {}


def test_one_clients_open_uploads_are_limited_together(connect) -> None:
    client, s = connect()
    g = s.gui
    big = (DEFAULT_MAX_BYTES // 2**20 - 5) * 2**20  # 45 MB, under the one-file limit
    first = start(g.player.speed, big, 45)
    client.send(first)
    wait_until(lambda: first["transfer_uuid"] in states(s))
    second = start(g.player.speed, big, 45)
    client.send(second)
    limit = f"allowed: up to {CLIENT_MAX_BYTES / 2**20:g} MB at a time"
    wait_until(lambda: limit in status(s))
    assert second["transfer_uuid"] not in states(s)
    assert list(guard(s).transfers) == [first["transfer_uuid"]]


def test_an_abandoned_transfer_is_dropped_with_what_it_held(connect) -> None:
    client, s = connect()
    guard(s).idle_s = 0.5
    begun = start(s.gui.player.speed, 3 * 2**20, 3)
    client.send(begun)
    client.send(part(begun, 0, b"y" * 2**20))
    wait_until(lambda: begun["transfer_uuid"] in states(s))
    assert len(states(s)[begun["transfer_uuid"]]["parts"]) in (0, 1)
    wait_until(lambda: begun["transfer_uuid"] not in states(s), timeout=5.0)  # nothing more sent
    assert guard(s).transfers == {}
    assert "the transfer stopped; dropped" in status(s)


def test_a_urdf_axis_of_two_numbers_is_refused_through_the_upload(connect) -> None:
    client, s = connect()
    robot = s.state.config.robot
    content = ARM.replace('<axis xyz="0 -1 0"/>', '<axis xyz="0 -1"/>', 1).encode()
    begun = start(s.gui.urdf_upload, len(content), 1, name="two.urdf")
    client.send(begun)
    client.send(part(begun, 0, content))
    wait_until(lambda: "has 2 numbers; allowed: 3 (x y z)" in status(s))
    assert s.state.config.robot == robot


def _stl(path: Path) -> Path:
    trimesh.creation.box(extents=(0.5, 0.05, 0.05)).export(path)
    return path


def _with_mesh(filename: str) -> bytes:
    return ARM.replace(CYLINDER, f'<geometry><mesh filename="{filename}"/></geometry>', 1).encode()


def _files_read(model: Any) -> set[str]:
    """The mesh files in a drawing (trimesh names a loaded file's geometry by the file)."""
    return {name for name in model.urdf.scene.geometry if not name.startswith("geometry_")}


def test_an_uploaded_urdf_reads_no_mesh_from_the_server(connect, tmp_path: Path) -> None:
    elsewhere = _stl(tmp_path / "someone-elses.stl")
    _, s = connect()
    s.gui.files.open_urdf("mine.urdf", _with_mesh(str(elsewhere)))
    assert s.state.config.robot.urdf == "mine.urdf"
    model = s.gui.files.urdf_models["mine.urdf"]
    assert model is not None and _files_read(model) == set()


def test_meshes_resolve_only_inside_the_chosen_folder(tmp_path: Path) -> None:
    folder = tmp_path / "robot"
    (folder / "meshes").mkdir(parents=True)
    inside = _stl(folder / "meshes" / "upper.stl")
    outside = _stl(tmp_path / "other.stl")
    (folder / "meshes" / "link.stl").symlink_to(outside)
    os.mkfifo(folder / "meshes" / "pipe.stl")
    (folder / "meshes" / "upper.obj").write_text("v 0 0 0\n", encoding="utf-8")
    resolve = mesh_resolver(str(folder))
    assert resolve("meshes/upper.stl") == str(inside)
    assert resolve("package://robot/meshes/upper.stl") == str(inside)
    assert resolve("package://other_name/meshes/upper.stl") == str(inside)
    for name in (
        str(outside), "../other.stl", "meshes/../../other.stl", "meshes/link.stl",
        "meshes/pipe.stl", "meshes/upper.obj", "/etc/passwd", "/proc/self/environ",
        "package://x/../../other.stl", "meshes/missing.stl",
    ):  # fmt: skip
        assert resolve(name) == "", name
    assert mesh_resolver(None)("meshes/upper.stl") == ""
    assert mesh_resolver("")(str(inside)) == ""
    # a URDF in the folder draws its own mesh and not the one outside
    model = load_arm_model(_with_mesh("meshes/upper.stl"), mesh_dir=str(folder))
    assert _files_read(model) == {"upper.stl"}
    model = load_arm_model(_with_mesh(str(outside)), mesh_dir=str(folder))
    assert _files_read(model) == set()


@pytest.mark.parametrize("name", ["/etc/passwd", "/proc/self/environ"])
def test_a_urdf_naming_a_system_file_draws_without_reading_it(name: str) -> None:
    model = load_arm_model(_with_mesh(name), mesh_dir="/")
    assert _files_read(model) == set()


def test_a_urdf_with_too_many_shapes_is_not_drawn(connect) -> None:
    from rehab_dashboard.library.urdf import MAX_SHAPES, UrdfError

    visual = f"<visual>{CYLINDER}</visual>"
    many = ARM.replace("</link>", visual * MAX_SHAPES + "</link>", 1).encode()
    with pytest.raises(UrdfError, match=f"visual shapes to draw; allowed: at most {MAX_SHAPES}"):
        load_arm_model(many)
    _, s = connect()
    robot = s.state.config.robot
    s.gui.files.open_urdf("many.urdf", many)
    assert f"allowed: at most {MAX_SHAPES}" in status(s)
    assert s.state.config.robot == robot


def test_a_sessions_record_of_a_urdf_path_reads_no_file(connect, tmp_path: Path) -> None:
    """A loaded session names its URDF by the path it was read from; the server draws only its
    own start URDF and this tab's uploads, and reads nothing else (not on the recompute pool)."""
    path = tmp_path / "arm.urdf"
    path.write_text(ARM, encoding="utf-8")
    _, s = connect()
    config = s.state.config.with_overrides({"robot.urdf": str(path)})
    s.state.load(config)
    assert s.state.wait_idle(20)
    wait_until(lambda: s.gui.shown is not None and s.gui.shown.config.robot.urdf == str(path))
    assert s.gui.scene.urdf is None  # the plain links: the file was not read
    assert str(path) not in s.gui.files.urdf_models
