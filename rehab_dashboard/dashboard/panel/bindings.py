"""Widgets bound to config keys, and the number fields a person types into.

A :class:`Bindings` object ties each :class:`Control` (one or a few widgets) to the config keys it
edits: a change in a widget becomes ``{"group.key": value, ...}`` for
:meth:`~rehab_dashboard.dashboard.session.SessionState.edit`, and :meth:`Bindings.write_all` shows
a whole config in the widgets without firing edits (a preset, a loaded session, a refused value put
back).

Numbers are typed into text fields and parsed on the server by the command line's own parser
(:func:`rehab_dashboard.core.config.parse_value` through ``Config.with_overrides``): viser's number
input drops what it cannot read as you type (``45,5`` became 455, ``1e9`` became 19), so a text
field is the only way to take exactly what was typed or refuse it out loud. A decimal comma, a
scientific notation and surrounding spaces are read; anything else is refused with the command
line's message, and the field shows the value in force again.

A browser sends a text field's value at every keystroke. Each keystroke is tried at once as a
*live* edit: text that reads as an allowed value runs straight away, as a slider would, and the
field is left as typed (rewriting "1." as "1" under the cursor would make "1.5" impossible to
type). Text that does not read yet ("1e", "-") waits. Once typing has paused for
:data:`TYPING_PAUSE_S` the text is read for good: the field shows how it was read ("45,5" → 45.5),
or, for text that is refused, the refusal is said and the field and the config go back to the
value before typing began.
"""

from __future__ import annotations

import contextlib
import html
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import viser

from rehab_dashboard.core.config import Config, ParamInfo, param_table
from rehab_dashboard.core.config.texts import field_label, help_text
from rehab_dashboard.dashboard.panel.notices import Guard

__all__ = [
    "TYPING_PAUSE_S",
    "Bindings",
    "Control",
    "Handle",
    "add_number",
    "allowed_range",
    "format_value",
    "key_hint",
    "key_info",
    "key_label",
    "refusal_html",
    "show",
    "shown_value",
]

Handle = Any
"""A viser GUI input handle (text, dropdown, checkbox, slider)."""

TYPING_PAUSE_S = 0.6
"""How long a typed number waits for the next keystroke before it is read for good [s]."""


@dataclass(frozen=True)
class Control:
    """Widgets that edit some config keys together."""

    handles: tuple[Handle, ...]
    read: Callable[[], dict[str, Any]]
    """The overrides the widgets stand for now."""
    write: Callable[[Config], None]
    """Show a config's values in the widgets."""
    check: Callable[[], None] | None = None
    """Raises :class:`~rehab_dashboard.core.config.ConfigError` for what the widgets hold that
    the config would take but the control does not (a term's parameter out of its range), as
    the config refuses a bad value."""


class Bindings:
    """The controls of one client's sidebar and the edit function they call.

    ``edit(overrides, control, live)`` is called with ``live=True`` for a keystroke tried at once
    (it should refuse nothing out loud and leave the field alone) and ``live=False`` for every
    other change, and for typed text once typing pauses.

    Args:
        edit: The edit function (see above).
        guard: Runs the widgets' callbacks and the edits of typing that paused
            (:class:`~rehab_dashboard.dashboard.panel.notices.Guard`).
        typing_pause_s: How long typed text waits for the next keystroke [s].
    """

    def __init__(
        self,
        edit: Callable[[dict[str, Any], Control, bool], None],
        *,
        guard: Guard,
        typing_pause_s: float = TYPING_PAUSE_S,
    ) -> None:
        self._edit = edit
        self._guard = guard
        self._pause = typing_pause_s
        self._controls: list[Control] = []
        self._local = threading.local()
        self._timers: dict[int, threading.Timer] = {}
        self._applying = 0
        self._timer_lock = threading.Lock()
        self.by_key: dict[str, Handle] = {}
        """The main widget of each config key (for tests and the Sessions tab)."""
        self.notes: dict[str, Handle] = {}
        """The refusal line under each number field (hidden while there is none)."""

    @contextlib.contextmanager
    def syncing(self) -> Iterator[None]:
        """Within this block, widget changes made by this thread fire no edits."""
        depth = getattr(self._local, "depth", 0)
        self._local.depth = depth + 1
        try:
            yield
        finally:
            self._local.depth = depth

    @property
    def is_syncing(self) -> bool:
        """Whether this thread is showing a config in the widgets."""
        return getattr(self._local, "depth", 0) > 0

    @property
    def controls(self) -> tuple[Control, ...]:
        """Every bound control."""
        return tuple(self._controls)

    def add(
        self,
        handles: Sequence[Handle],
        read: Callable[[], dict[str, Any]],
        write: Callable[[Config], None],
        check: Callable[[], None] | None = None,
    ) -> Control:
        """Bind widgets: any change in one of them edits the keys ``read`` returns (refused as
        the config refuses a value when ``check`` raises; see :attr:`Control.check`)."""
        control = Control(tuple(handles), read, write, check)
        self._controls.append(control)
        for handle in handles:
            typed = isinstance(handle, viser.GuiTextHandle)
            handle.on_update(
                lambda ev, c=control, t=typed: self._guard.run(lambda: self._changed(c, ev, t))
            )
        return control

    def simple(self, key: str, handle: Handle) -> Control:
        """Bind one widget to one key."""
        self.by_key[key] = handle
        return self.add(
            [handle], lambda: {key: handle.value}, lambda cfg: show(handle, cfg.get(key))
        )

    def _changed(self, control: Control, ev: Any, typed: bool) -> None:
        if self.is_syncing:
            return
        if typed and getattr(ev, "client", None) is not None and self._pause > 0:
            # A keystroke from a browser: read the text once typing pauses.
            with self._timer_lock:
                old = self._timers.pop(id(control), None)
                if old is not None:
                    old.cancel()
                timer = threading.Timer(self._pause, self._typed, args=(control,))
                timer.daemon = True
                self._timers[id(control)] = timer
                timer.start()
            self._edit(control.read(), control, True)
            return
        self._edit(control.read(), control, False)

    @property
    def pending(self) -> bool:
        """Whether a typed edit waits for typing to pause (or is being applied)."""
        with self._timer_lock:
            return bool(self._timers) or self._applying > 0

    def submit(self, control: Control) -> None:
        """Edit what ``control`` stands for now (a control whose widgets are not inputs)."""
        if not self.is_syncing:
            self._edit(control.read(), control, False)

    def _typed(self, control: Control) -> None:
        with self._timer_lock:
            self._timers.pop(id(control), None)
            self._applying += 1
        try:
            self._guard.run(lambda: self._edit(control.read(), control, False))
        finally:
            with self._timer_lock:
                self._applying -= 1

    def cancel(self) -> None:
        """Drop the edits still waiting for typing to pause."""
        with self._timer_lock:
            for timer in self._timers.values():
                timer.cancel()
            self._timers.clear()

    def number(self, gui: viser.GuiApi, key: str, config: Config) -> Handle:
        """A number field of ``key`` (:func:`add_number`) and, right under it, the line that
        says why a value typed there was refused (hidden until one is)."""
        handle = add_number(gui, key, config)
        self.notes[key] = gui.add_html("", visible=False)
        return handle

    def show_refusal(self, keys: Sequence[str], message: str) -> None:
        """Say ``message`` under the fields of ``keys``; it stays until they take a value."""
        for key in keys:
            note = self.notes.get(key)
            if note is not None:
                note.content = refusal_html(key, message)
                note.visible = True

    def clear_refusals(self, keys: Sequence[str] | None = None) -> None:
        """Hide the refusal under the fields of ``keys`` (every field when None)."""
        for key in self.notes if keys is None else keys:
            note = self.notes.get(key)
            if note is not None and note.visible:
                note.visible = False

    @property
    def refusals(self) -> dict[str, str]:
        """The refusal shown under each field that has one (its HTML)."""
        return {k: str(n.content) for k, n in self.notes.items() if n.visible}

    def write(self, control: Control, config: Config) -> None:
        """Show ``config`` in one control, without edits."""
        with self.syncing():
            control.write(config)

    def write_all(self, config: Config) -> None:
        """Show ``config`` in every control, without edits."""
        with self.syncing():
            for control in self._controls:
                control.write(config)


def refusal_html(key: str, message: str) -> str:
    """The line under a field that refused a value: the refusal, in red."""
    return (
        f"<div class='rehab-refusal' data-key='{html.escape(key)}' aria-live='polite' "
        "style='color:#b71c1c;font-size:12px;line-height:1.3;padding:0 10px 4px'>"
        f"⚠ {html.escape(message, quote=False)}</div>"
    )


def format_value(value: Any) -> str:
    """A config value as a number field shows it (``30``, ``0.0001``, ``2.5e-07``; empty for
    None)."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return format(value, ".12g")
    return str(value)


def shown_value(value: Any, digits: int = 4) -> str:
    """A config value as a sentence shows it: numbers to ``digits`` significant digits, as a
    person would type them (``0.3975`` for 0.397507113531, ``100``, ``1e+09``), lists of numbers
    likewise, ``none`` for None and ``on``/``off`` for a switch."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return format(value, f".{digits}g") if abs(value) < 1e15 else format(value, ".3g")
    if isinstance(value, list | tuple):
        return "[" + ", ".join(shown_value(v, digits) for v in value) + "]"
    return str(value)


def show(handle: Handle, value: Any) -> None:
    """Show a config value in a widget (a text field gets :func:`format_value`; a slider's
    range widens to hold the value)."""
    if isinstance(handle, viser.GuiTextHandle):
        text: Any = handle
        text.value = format_value(value)
        return
    if isinstance(value, int | float) and not isinstance(value, bool):
        lo, hi = getattr(handle, "min", None), getattr(handle, "max", None)
        if hi is not None and value > hi:
            handle.max = value
        if lo is not None and value < lo:
            handle.min = value
        if isinstance(handle.value, int) and not isinstance(handle.value, bool):
            value = round(value)
    handle.value = value


_INFO: dict[str, ParamInfo] = {}


def _table() -> dict[str, ParamInfo]:
    if not _INFO:
        _INFO.update({p.key: p for p in param_table(Config())})
    return _INFO


def key_info(key: str) -> ParamInfo:
    """The parameter table's row of ``key``: unit, allowed values, label, help text."""
    return _table()[key]


def allowed_range(key: str) -> str:
    """The allowed values of ``key`` as ``--show-config`` prints them (``[0, 10000]``)."""
    info = _table().get(key)
    return info.allowed if info is not None else ""


def key_label(key: str) -> str:
    """The label of a field of ``key``, with its unit (``K_P [1/s²]``)."""
    return field_label(key, key_info(key).unit)


def key_hint(key: str) -> str:
    """The hover help of a field of ``key``: the key's words, unit, allowed values and key
    (empty for a name that is not a key)."""
    info = _table().get(key)
    return help_text(key, info.unit, info.allowed) if info is not None else ""


def add_number(gui: viser.GuiApi, key: str, config: Config) -> Handle:
    """A text field for ``key`` holding the config's value, labelled and explained by the key's
    words (:mod:`rehab_dashboard.core.config.texts`)."""
    return gui.add_text(
        key_label(key), initial_value=format_value(config.get(key)), hint=key_hint(key)
    )
