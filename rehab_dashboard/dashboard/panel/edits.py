"""What an edit of one tab's sidebar does: tried, refused out loud or accepted, and followed.

:class:`Edits` is the part of :class:`~rehab_dashboard.dashboard.panel.sidebar.DashboardGui`
that its :class:`~rehab_dashboard.dashboard.panel.bindings.Bindings` call with a control's
values. A value is checked (a spasm window within the period too,
:func:`~rehab_dashboard.dashboard.panel.status.check_window`) and given to the session; a refused
one is said (:class:`~rehab_dashboard.dashboard.panel.feedback.Feedback`) and put back in its
widget.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.dashboard.panel.bindings import Bindings, Control
from rehab_dashboard.dashboard.panel.feedback import Feedback
from rehab_dashboard.dashboard.panel.status import check_window, refusal
from rehab_dashboard.dashboard.session import SessionState

__all__ = ["Edits"]


class Edits:
    """The edits of one tab's controls.

    Args:
        state: The tab's session (edited).
        bindings: The controls (a refused value is put back, an accepted one shown as read).
        feedback: Says a refusal and what an edit's result calls for.
        config_changed: Follows an accepted config (``config, rules_changed=``) in the widgets
            that depend on it.
    """

    def __init__(
        self,
        state: SessionState,
        bindings: Bindings,
        feedback: Feedback,
        config_changed: Callable[..., None],
    ) -> None:
        self._state = state
        self._bindings = bindings
        self._feedback = feedback
        self._config_changed = config_changed
        self._typing_base: dict[int, Config] = {}
        """The config before a control's first live keystroke, until typing pauses."""

    def edit(self, overrides: dict[str, Any], control: Control, live: bool = False) -> None:
        """Apply a control's values; ``live`` for a keystroke tried as it is typed (see
        :mod:`~rehab_dashboard.dashboard.panel.bindings`): it is refused silently and never
        rewrites the field, and the config before the first keystroke is kept, so that text
        refused when typing pauses puts back the value the person had, not a half-typed one.

        Args:
            overrides: ``{"group.key": value}`` the control stands for.
            control: The control edited.
            live: A keystroke tried at once.
        """
        state, before = self._state, self._state.config
        if live:
            self._typing_base.setdefault(id(control), before)
        base = self._typing_base.get(id(control), before) if not live else before
        try:
            if control.check is not None:
                control.check()
            check_window(before.with_overrides(overrides), overrides)
            config = state.edit(overrides, live=live)
        except ConfigError as exc:
            if live:
                return
            self._typing_base.pop(id(control), None)
            self._feedback.refused(refusal(str(exc), overrides), list(overrides))
            if base is not before:
                with contextlib.suppress(ConfigError):
                    state.edit({key: base.get(key) for key in overrides})
            self._bindings.write(control, state.config)
            return
        if not live:
            self._typing_base.pop(id(control), None)
            self._bindings.write(control, config)  # shows how the text was read ("45,5" → 45.5)
            self._feedback.accepted(list(overrides))
            if config == before:  # typing paused on the value its live edit already ran
                self._feedback.finished(state.outcome, state.generation)
        fuzzy, was = config.fuzzy, before.fuzzy
        self._config_changed(
            config, rules_changed=(fuzzy.rules, fuzzy.system) != (was.rules, was.system)
        )
