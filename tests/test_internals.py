"""The server room's wrappers of viser's internals fail closed: a viser whose internals changed
stops the dashboard at start, naming what is missing, instead of serving without a check."""

from __future__ import annotations

import socket
from typing import get_type_hints

import numpy as np
import pytest
import viser
from viser import _messages

from rehab_dashboard.core.config import Config
from rehab_dashboard.dashboard.app import Dashboard
from rehab_dashboard.dashboard.server import internals
from rehab_dashboard.dashboard.server.internals import (
    check_internals,
    share_prop_hints,
    speed_up_handles,
)


def _bound(port: int) -> bool:
    """Whether a server still listens on ``port`` (as a new server would bind it: reusing an
    address whose connections are closing)."""
    with socket.socket() as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind(("127.0.0.1", port))
        except OSError:
            return True
    return False


def test_the_installed_viser_has_every_internal_the_guards_use(warmed: Config) -> None:
    check_internals()
    d = Dashboard(warmed, port=0, extensions=())
    try:
        check_internals(d.server)
    finally:
        d.stop()


@pytest.mark.parametrize("message", sorted(internals.MESSAGE_FIELDS))
def test_a_message_viser_no_longer_has_is_named(
    monkeypatch: pytest.MonkeyPatch, message: str
) -> None:
    monkeypatch.delattr(_messages, message)
    with pytest.raises(RuntimeError, match=rf"missing or changed: viser\._messages\.{message}\b"):
        check_internals()


def test_a_renamed_field_stops_the_start(warmed: Config, monkeypatch: pytest.MonkeyPatch) -> None:
    fields = dict(internals.MESSAGE_FIELDS)
    fields["FileTransferStartUpload"] = (*fields["FileTransferStartUpload"], "declared_size")
    monkeypatch.setattr(internals, "MESSAGE_FIELDS", fields)
    with pytest.raises(RuntimeError, match=r"FileTransferStartUpload\.declared_size"):
        Dashboard(warmed, port=0, extensions=())


def test_a_handler_viser_no_longer_registers_stops_the_start_and_frees_the_port(
    warmed: Config, monkeypatch: pytest.MonkeyPatch
) -> None:
    import viser.infra._infra as infra

    real = infra.WebsockMessageHandler.register_handler
    ports: list[int] = []

    def register(self, message_cls, callback):  # type: ignore[no-untyped-def]
        if message_cls is not _messages.FileTransferPart:
            real(self, message_cls, callback)

    monkeypatch.setattr(infra.WebsockMessageHandler, "register_handler", register)
    real_check = internals.check_internals

    def check(server=None):  # type: ignore[no-untyped-def]
        if server is not None:
            ports.append(int(server.get_port()))
        real_check(server)

    monkeypatch.setattr("rehab_dashboard.dashboard.app.dashboard.check_internals", check)
    with pytest.raises(RuntimeError, match=r"a handler of viser\._messages\.FileTransferPart"):
        Dashboard(warmed, port=0, extensions=())
    assert ports and not _bound(ports[0]), "the refused server still holds its port"


def test_handles_share_one_table_of_hints_per_props_class() -> None:
    """What viser worked out once per handle, behind one lock for all of them, is one table per
    props class: the same hints, and a handle's props still read and write through them."""
    assert share_prop_hints() is True
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        a = server.gui.add_text("A", initial_value="1")
        b = server.gui.add_text("B", initial_value="2")
        slider = server.gui.add_slider("S", min=0, max=10, step=1, initial_value=3)
        assert a._prop_hints is b._prop_hints
        assert a._prop_hints == get_type_hints(type(a._impl.props))
        assert slider._prop_hints == get_type_hints(type(slider._impl.props))
        assert slider._prop_hints is not a._prop_hints
        a.label, slider.max = "A, renamed", 20
        assert (a.label, a._impl.props.label, slider.max) == ("A, renamed", "A, renamed", 20)
        assert share_prop_hints() is True  # a second call changes nothing
    finally:
        server.stop()


def test_values_are_cast_as_viser_casts_them() -> None:
    """The cast put in place of viser's gives what viser's gives, type and values."""
    assert speed_up_handles() == (True, True)
    viser_cast = internals._REPLACED["_cast_value_recursive"]
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        chart = server.gui.add_uplot((np.arange(3.0), np.ones(3)), ({}, {}))
        box = server.scene.add_box("/b", color=(10, 20, 30))
        hints = {**chart._prop_hints, **box._prop_hints}
        cases = [
            ("data", (np.arange(4, dtype=np.float32), [1, 2, 3, 4])),
            ("color", np.array([0.5, 1.0, 0.0])),
            ("color", np.array([10, 300, 20])),
            ("title", "a title"),
            ("series", ({"label": "x"}, {"label": "y"})),
        ]
        for name, value in cases:
            ours = internals._cast_value_recursive(chart, hints[name], value, name)
            theirs = viser_cast(chart, hints[name], value, name)
            assert type(ours) is type(theirs), name
            flat_ours = ours if isinstance(ours, tuple) else (ours,)
            flat_theirs = theirs if isinstance(theirs, tuple) else (theirs,)
            for a, b in zip(flat_ours, flat_theirs, strict=True):
                if isinstance(b, np.ndarray):
                    assert a.dtype == b.dtype and np.array_equal(a, b), name
                else:
                    assert a == b, name
        chart.data = (np.arange(5, dtype=np.float32), np.zeros(5))
        assert chart.data[0].dtype == np.float64 and chart.data[0][4] == 4.0
    finally:
        server.stop()
