"""The extension tabs of a dashboard (*Sessions*, *Cohort*, *Classroom*): how they are added."""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence

import viser

from rehab_dashboard.dashboard.panel.later import LaterPlots
from rehab_dashboard.dashboard.panel.notices import Notifier
from rehab_dashboard.dashboard.session import SessionState

__all__ = ["ExtensionTab", "add_extensions"]

log = logging.getLogger(__name__)

ExtensionTab = Callable[
    [viser.ClientHandle, SessionState, viser.GuiTabGroupHandle, Notifier], object
]
"""``add_tab(client, state, tabs, notes)``: adds a tab to the sidebar's tab group (e.g.
*Sessions*), saying what it has to say in ``notes``, the browser tab's one notification slot
(and running its callbacks in a :class:`~rehab_dashboard.dashboard.panel.notices.Guard` of it).
If what it returns has an ``add_wide(panel)`` method, that is called at once with the plots
panel (the place for its wide plots and tables, in a tab of that panel); if it has an
``add_plots()`` method, that is called once the page has drawn its first result (the place for
plotly figures: see :mod:`.later`)."""


def add_extensions(
    extensions: Sequence[ExtensionTab],
    client: viser.ClientHandle,
    state: SessionState,
    tabs: viser.GuiTabGroupHandle,
    notes: Notifier,
    *,
    panel: object,
    later: LaterPlots,
) -> list[object]:
    """Add each extension tab; what each ``add_tab`` returned, in order (one that raises is
    logged and left out, the others still added).

    Args:
        extensions: The tabs' ``add_tab`` functions.
        client: The browser tab's client.
        state: Its session.
        tabs: The sidebar's tab group.
        notes: The browser tab's notification slot.
        panel: The plots panel (for ``add_wide``).
        later: Where ``add_plots`` is queued (run once the first result is drawn).
    """
    made_all: list[object] = []
    for add_tab in extensions:
        try:
            made = add_tab(client, state, tabs, notes)
            add_wide = getattr(made, "add_wide", None)
            if callable(add_wide):
                add_wide(panel)
        except Exception:
            log.exception("extension tab failed")
            continue
        made_all.append(made)
        add_plots = getattr(made, "add_plots", None)
        if callable(add_plots):
            later.adders.append(add_plots)
    return made_all
