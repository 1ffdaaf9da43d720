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
import logging
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import viser

from rehab_dashboard.core.config import Config, param_table

__all__ = [
    "TYPING_PAUSE_S",
    "Bindings",
    "Control",
    "Handle",
    "NumberSpec",
    "add_number",
    "allowed_range",
    "format_value",
    "show",
]

log = logging.getLogger(__name__)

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


class Bindings:
    """The controls of one client's sidebar and the edit function they call.

    ``edit(overrides, control, live)`` is called with ``live=True`` for a keystroke tried at once
    (it should refuse nothing out loud and leave the field alone) and ``live=False`` for every
    other change, and for typed text once typing pauses.
    """

    def __init__(
        self,
        edit: Callable[[dict[str, Any], Control, bool], None],
        *,
        typing_pause_s: float = TYPING_PAUSE_S,
    ) -> None:
        self._edit = edit
        self._pause = typing_pause_s
        self._controls: list[Control] = []
        self._local = threading.local()
        self._timers: dict[int, threading.Timer] = {}
        self._applying = 0
        self._timer_lock = threading.Lock()
        self.by_key: dict[str, Handle] = {}
        """The main widget of each config key (for tests and the Sessions tab)."""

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
    ) -> Control:
        """Bind widgets: any change in one of them edits the keys ``read`` returns."""
        control = Control(tuple(handles), read, write)
        self._controls.append(control)
        for handle in handles:
            typed = isinstance(handle, viser.GuiTextHandle)
            handle.on_update(lambda ev, c=control, t=typed: self._changed(c, ev, t))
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
            self._edit(control.read(), control, False)
        except Exception:  # the server survives any callback
            log.exception("typed edit failed")
        finally:
            with self._timer_lock:
                self._applying -= 1

    def cancel(self) -> None:
        """Drop the edits still waiting for typing to pause."""
        with self._timer_lock:
            for timer in self._timers.values():
                timer.cancel()
            self._timers.clear()

    def write(self, control: Control, config: Config) -> None:
        """Show ``config`` in one control, without edits."""
        with self.syncing():
            control.write(config)

    def write_all(self, config: Config) -> None:
        """Show ``config`` in every control, without edits."""
        with self.syncing():
            for control in self._controls:
                control.write(config)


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


@dataclass(frozen=True)
class NumberSpec:
    """A number field of a config key."""

    key: str
    label: str
    hint: str = ""


_ALLOWED: dict[str, str] = {}


def allowed_range(key: str) -> str:
    """The allowed values of ``key`` as ``--show-config`` prints them (``[0, 10000]``)."""
    if not _ALLOWED:
        _ALLOWED.update({p.key: p.allowed for p in param_table(Config())})
    return _ALLOWED.get(key, "")


def add_number(gui: viser.GuiApi, spec: NumberSpec, config: Config) -> Handle:
    """A text field for ``spec`` holding the config's value; its hint gives the allowed range."""
    allowed = allowed_range(spec.key)
    hint = "; ".join(x for x in (spec.hint, f"{spec.key}, allowed: {allowed}") if x)
    return gui.add_text(spec.label, initial_value=format_value(config.get(spec.key)), hint=hint)
