"""The *.fis* and URDF files of the dashboard: download and open the fuzzy system, open a robot.

:class:`ModelFiles` is a part of :class:`~rehab_dashboard.dashboard.panel.sidebar.DashboardGui`,
handed the widgets it serves and the sidebar's way of editing: a refused file changes nothing and
says why (the status line and a notification); the values a file brings are edits like any
other, so they can be undone by *Reset to preset*.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from rehab_dashboard.core.config import Config, ConfigError

if TYPE_CHECKING:
    import threading

    import viser

    from rehab_dashboard.dashboard.panel.bindings import Bindings, Control
    from rehab_dashboard.dashboard.panel.notices import Guard
    from rehab_dashboard.dashboard.panel.rules import RuleEditor
    from rehab_dashboard.dashboard.scene.arm import ArmScene
    from rehab_dashboard.dashboard.session import SessionState

__all__ = ["ModelFiles"]

log = logging.getLogger(__name__)


class ModelFiles:
    """*Download .fis*, *Open .fis* and *Open robot URDF* of one tab.

    Args:
        client: The tab's viser client (downloads, upload limits).
        state: The tab's session.
        start: The config the server was started with (its URDF is drawn from its folder).
        rules: The *Fuzzy rules* tab (its .fis buttons and its control).
        urdf_upload: The *Open robot URDF* button.
        bindings: The sidebar's controls (shown the robot of an opened URDF).
        scene: The 3D view (draws the URDF).
        lock: The sidebar's lock (held while the scene changes).
        guard: Runs the buttons' callbacks.
        refuse: Says a refusal (status line and notification).
        edit: The sidebar's edit of a control's values (refusals said under their fields).
        config_changed: Follows a config accepted outside an edit (the robot of a URDF).
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        state: SessionState,
        start: Config,
        *,
        rules: RuleEditor,
        urdf_upload: Any,
        bindings: Bindings,
        scene: ArmScene,
        lock: threading.RLock,
        guard: Guard,
        refuse: Callable[[str], None],
        edit: Callable[[dict[str, Any], Control], None],
        config_changed: Callable[[Config], None],
    ) -> None:
        self.client = client
        self.state = state
        self._start = start
        self.rules = rules
        self.urdf_upload = urdf_upload
        self._bindings = bindings
        self._scene = scene
        self._lock = lock
        self._refuse = refuse
        self._edit = edit
        self._config_changed = config_changed
        self._notes = guard.notes
        self.urdf_models: dict[str, Any] = {}
        """The drawings of the URDFs this tab may show, by name (the start one, the last upload)."""
        self._urdf_drawn = ""
        rules.fis_download.on_click(guard.on_event(self.send_fis))
        rules.fis_upload.on_upload(guard.on_event(self._open_fis))
        urdf_upload.on_upload(guard.on_event(self._open_urdf))
        self._limit_uploads()

    def send_fis(self) -> None:
        """What *Download .fis* does: the tab's fuzzy system as a MATLAB .fis download."""
        from rehab_dashboard.library.fis import fis_text

        content = fis_text(self.state.config.fuzzy).encode("utf-8")
        self.client.send_file_download("rehab-recovery.fis", content, save_immediately=True)

    def _open_fis(self) -> None:
        upload = self.rules.fis_upload.value
        self.open_fis(upload.name or "upload.fis", upload.content)

    def open_fis(self, name: str, content: bytes) -> None:
        """What *Open .fis* does: its rules and terms become the config's (or, for a system of
        another shape, ``fuzzy.system``); a refusal shown, and the line saying its inputs are
        clipped to its own ranges when they are not the normalised ones."""
        from rehab_dashboard.core.config.fuzzy_system import parse_system, range_note
        from rehab_dashboard.library.fis import fis_values

        try:
            overrides = fis_values(content, source=name)
        except ConfigError as exc:
            self._refuse(str(exc))
            return
        overrides["fuzzy.fis"] = name
        self._edit(overrides, self.rules.control)
        note = (
            range_note(parse_system(overrides["fuzzy.system"])) if overrides["fuzzy.system"] else ""
        )
        if note:
            self._notes.say("Inputs clipped to the file's ranges", note, "orange")

    def _limit_uploads(self) -> None:
        """The URDF and .fis buttons take files up to what the command line reads (1 MB), and
        count in the client's total (:mod:`rehab_dashboard.dashboard.server.uploads`)."""
        from rehab_dashboard.dashboard.server.uploads import UploadLimit, limit_uploads
        from rehab_dashboard.library.fis import MAX_BYTES as MAX_FIS_BYTES
        from rehab_dashboard.library.urdf import MAX_URDF_BYTES

        limit_uploads(
            self.client.gui,
            [
                (self.urdf_upload, UploadLimit(MAX_URDF_BYTES, "URDF")),
                (self.rules.fis_upload, UploadLimit(MAX_FIS_BYTES, ".fis file")),
            ],
            self._refuse,
        )

    def _open_urdf(self) -> None:
        upload = self.urdf_upload.value
        self.open_urdf(upload.name or "upload.urdf", upload.content)

    def open_urdf(self, name: str, content: bytes) -> None:
        """What *Open robot URDF* does: the arm's values become robot.*, drawn with ViserUrdf.

        The file is parsed and its drawing built here, on the upload's thread, never on the
        recompute pool's; it draws no mesh (an upload names no file on the server)."""
        from rehab_dashboard.library.urdf import load_arm_model, urdf_values

        try:
            overrides = urdf_values(content, source=name)
            model = load_arm_model(content, source=name)
        except ConfigError as exc:
            self._refuse(str(exc))
            return
        self.urdf_models = {self._start.robot.urdf: self._start_model(), name: model}
        overrides["robot.urdf"] = name
        try:
            config = self.state.edit(overrides)
        except ConfigError as exc:
            self._refuse(str(exc))
            return
        self._bindings.write_all(config)
        self._config_changed(config)

    def _start_model(self) -> Any:
        """The drawing of the URDF the server was started with (read once, from the folder the
        person serving chose, meshes from that folder only); None when there is none."""
        from pathlib import Path

        from rehab_dashboard.library.urdf import load_arm_model, read_description

        name = self._start.robot.urdf
        if not name:
            return None
        if name not in self.urdf_models:
            model = None
            try:
                data = read_description(name, self._start.robot.xacro_args)
                model = load_arm_model(data, source=name, mesh_dir=str(Path(name).parent))
            except ConfigError:  # an unreadable file draws the plain links; the values stay
                log.warning("cannot draw %s; drawing the plain links", name, exc_info=True)
            self.urdf_models[name] = model
        return self.urdf_models[name]

    def follow_urdf(self, config: Config) -> None:
        """Draw the robot of ``robot.urdf``: an upload of this tab or the server's start URDF,
        as prepared when it came (no file is read or parsed here: this runs on the recompute
        pool's threads); any other name (a session's record) draws the plain links."""
        name = config.robot.urdf
        if name == self._urdf_drawn:
            return
        self._urdf_drawn = name
        model = self._start_model() if name == self._start.robot.urdf else None
        if name in self.urdf_models:
            model = self.urdf_models[name]
        with self._lock:
            self._scene.set_urdf(model)
