"""The private names of viser and websockets that the server room relies on, checked at start.

viser 1.1.1 offers no public hook on the HTTP request, on a GUI update before it is cast, or on
an upload before it is buffered; :mod:`~rehab_dashboard.dashboard.server.access`,
:mod:`~rehab_dashboard.dashboard.server.guards` and
:mod:`~rehab_dashboard.dashboard.server.uploads` wrap viser's internals instead. Each of those
internals is listed here with the shape the wrappers expect, and :func:`check_internals` runs
before the dashboard serves anything: a viser or websockets whose internals moved or changed
stops the server at start with the name that is missing, so a limit or a check is never dropped
silently.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import logging
import threading
from typing import Any, get_type_hints

import numpy as np
import numpy.typing as npt
import viser
import websockets.asyncio.server
from viser import _assignable_props_api, _messages
from websockets.http11 import Request

__all__ = [
    "MESSAGE_FIELDS",
    "check_internals",
    "quick_casts",
    "share_prop_hints",
    "speed_up_handles",
    "upgrade_request",
]

log = logging.getLogger(__name__)

MESSAGE_FIELDS: dict[str, tuple[str, ...]] = {
    "GuiUpdateMessage": ("uuid", "updates"),
    "FileTransferStartUpload": (
        "source_component_uuid",
        "transfer_uuid",
        "filename",
        "size_bytes",
    ),
    "FileTransferPart": ("source_component_uuid", "transfer_uuid", "content"),
}
"""The viser messages the guards read, with the fields they read."""

_GUI_ATTRIBUTES = (
    "_websock_interface",
    "_gui_input_handle_from_uuid",
    "_current_file_upload_states",
)


def _fields(cls: Any) -> set[str]:
    names = set(getattr(cls, "__annotations__", {}))
    for base in getattr(cls, "__mro__", ())[1:]:
        names |= set(getattr(base, "__annotations__", {}))
    return names


def check_internals(server: viser.ViserServer | None = None) -> None:
    """Raise RuntimeError naming the first internal of viser or websockets that is not as the
    server room expects (``server``: also check a running server's GUI and handlers)."""
    problems: list[str] = []
    try:
        params = inspect.signature(websockets.asyncio.server.serve).parameters
    except (TypeError, ValueError):
        params = {}  # type: ignore[assignment]
    if "process_request" not in params:
        problems.append("websockets.asyncio.server.serve(process_request=...)")
    for name, fields in MESSAGE_FIELDS.items():
        cls = getattr(_messages, name, None)
        if cls is None:
            problems.append(f"viser._messages.{name}")
            continue
        missing = [f for f in fields if f not in _fields(cls)]
        if missing:
            problems.append(f"viser._messages.{name}.{missing[0]}")
    if server is not None:
        live = getattr(getattr(server, "_websock_server", None), "_live_connections", None)
        if not isinstance(live, dict):
            problems.append("viser's _websock_server._live_connections")
        gui = server.gui
        for attribute in _GUI_ATTRIBUTES:
            if not hasattr(gui, attribute):
                problems.append(f"viser.GuiApi.{attribute}")
        handlers = getattr(getattr(gui, "_websock_interface", None), "_incoming_handlers", None)
        if not isinstance(handlers, dict):
            problems.append("viser's _websock_interface._incoming_handlers")
        else:
            for name in MESSAGE_FIELDS:
                cls = getattr(_messages, name, None)
                if cls is not None and not handlers.get(cls):
                    problems.append(f"a handler of viser._messages.{name}")
    if problems:
        raise RuntimeError(
            f"viser {viser.__version__} is not the one this dashboard guards (missing or changed: "
            f"{', '.join(problems)}); refusing to serve without its limits and checks"
        )


def upgrade_request(server: viser.ViserServer, client_id: int) -> Request | None:
    """The WebSocket upgrade request a connected client came with (its path holds its token and
    its tab's key), None when that client is gone. viser keeps each client's connection in
    ``_websock_server._live_connections`` (checked by :func:`check_internals`)."""
    connection = server._websock_server._live_connections.get(client_id)
    request = getattr(connection, "request", None)
    return request if isinstance(request, Request) else None


_HINTS_SOURCE = "get_type_hints(type(self._impl.props))"


def share_prop_hints() -> bool:
    """Have every viser handle read its props' type hints from one table per props class.

    viser 1.1.1 works out ``get_type_hints`` of a handle's props class once per *handle*, in a
    ``functools.cached_property`` whose lock (Python 3.11) is one for all handles: thirty tabs
    joining at once built their dashboards one at a time behind it. The hints depend on the
    props class only, so one table per class gives every handle the same values. Applied only
    when viser's property is the one described (its source is checked); otherwise viser is left
    as it is and this returns False (a slower start, nothing unchecked)."""
    base = _assignable_props_api.AssignablePropsBase
    current = base.__dict__.get("_prop_hints")
    if isinstance(current, property) and getattr(current.fget, "_rehab_shared", False):
        return True
    try:
        source = inspect.getsource(current.func)  # type: ignore[union-attr]
    except (AttributeError, OSError, TypeError):
        source = ""
    if not isinstance(current, functools.cached_property) or _HINTS_SOURCE not in source:
        log.warning("viser's AssignablePropsBase._prop_hints changed; left as it is")
        return False
    tables: dict[type, dict[str, Any]] = {}
    lock = threading.Lock()

    def prop_hints(handle: Any) -> dict[str, Any]:
        cls = type(handle._impl.props)
        table = tables.get(cls)
        if table is None:
            table = get_type_hints(cls)
            with lock:
                table = tables.setdefault(cls, table)
        return table

    prop_hints._rehab_shared = True  # type: ignore[attr-defined]
    base._prop_hints = property(prop_hints)  # type: ignore[assignment,method-assign]
    return True


_CAST_SOURCE_SHA256 = "d6c2f32c36664ee7e0f0c7e4b871b06dcdeda7153dbbf7514ad52f92e3b54654"
"""viser 1.1.1's ``AssignablePropsBase._cast_value_recursive``, whose work :func:`quick_casts`
does the same way."""
_REPLACED: dict[str, Any] = {}
"""viser's own functions that were put aside (tests compare them with what replaced them)."""
_F16, _F32, _F64 = npt.NDArray[np.float16], npt.NDArray[np.float32], npt.NDArray[np.float64]
_U8 = npt.NDArray[np.uint8]


def _cast_value_recursive(self: Any, hint: Any, value: Any, prop_name: str) -> Any:
    """viser's cast of a prop's new value to its type hint, step for step, with the four array
    aliases made once (viser builds each ``npt.NDArray[...]`` again at every comparison, for
    every element of a chart's data)."""
    if hint == _F16:
        return np.asarray(value).astype(np.float16)
    elif hint == _F32:
        return np.asarray(value).astype(np.float32)
    elif hint == _F64:
        return np.asarray(value).astype(np.float64)
    elif hint == _U8 and "color" in prop_name:
        return _assignable_props_api.colors_to_uint8(value)
    if isinstance(value, np.ndarray):
        return value
    if (
        isinstance(value, tuple)
        and hasattr(hint, "__origin__")
        and hint.__origin__ is tuple
        and hasattr(hint, "__args__")
        and len(hint.__args__) == 2
        and hint.__args__[1] is ...
    ):
        element_type = hint.__args__[0]
        return tuple(self._cast_value_recursive(element_type, item, prop_name) for item in value)
    return value


def quick_casts() -> bool:
    """Put :func:`_cast_value_recursive` in place of viser's, when viser's is the one it repeats
    (the hash of its source is checked); otherwise viser is left as it is and this returns
    False."""
    base = _assignable_props_api.AssignablePropsBase
    current = base.__dict__.get("_cast_value_recursive")
    if current is _cast_value_recursive:
        return True
    try:
        digest = hashlib.sha256(inspect.getsource(current).encode()).hexdigest()  # type: ignore[arg-type]
    except (OSError, TypeError):
        digest = ""
    if digest != _CAST_SOURCE_SHA256:
        log.warning("viser's AssignablePropsBase._cast_value_recursive changed; left as it is")
        return False
    _REPLACED["_cast_value_recursive"] = current
    base._cast_value_recursive = _cast_value_recursive  # type: ignore[method-assign]
    return True


def speed_up_handles() -> tuple[bool, bool]:
    """:func:`share_prop_hints` and :func:`quick_casts`: what each viser handle does at every
    assignment, done once per class; returns whether each was applied."""
    return share_prop_hints(), quick_casts()
