"""The *Patient twin* folder of the *Sessions* tab: a twin fitted to a saved recording.

*Fit a twin* fits the limb model to the recording picked in *Saved session*
(:func:`rehab_dashboard.library.twin.fit_twin`, with this tab's config as the fixed parts, and per
repetition when *Per repetition* is ticked) and shows the estimates with their 95 % intervals,
what the recording cannot tell, the fit per joint and any spasm, and the recorded interaction
torque against the twin's. *Open twin in player* loads the twin's config into the dashboard, to
try the controllers on this patient.
"""

from __future__ import annotations

import html
import math
from typing import TYPE_CHECKING, Any

import viser

from rehab_dashboard.library.store import StoreError

if TYPE_CHECKING:
    from collections.abc import Callable

    from rehab_dashboard.dashboard.panel.notices import Guard, Notifier
    from rehab_dashboard.dashboard.session import SessionState
    from rehab_dashboard.library.io import SavedSession
    from rehab_dashboard.library.recording import Recording
    from rehab_dashboard.library.twin import TwinFit

__all__ = ["TwinPanel", "estimates_html"]


def estimates_html(fit: TwinFit) -> str:
    """The estimates, the warnings, the fit per joint and the bursts, as the panel shows them."""
    rows = []
    for e in fit.stats.estimates:
        told = e.key.removeprefix("limb.") in fit.identifiable
        span = f"{e.low:.4g} – {e.high:.4g}" if math.isfinite(e.se) else "—"
        unit = "" if e.unit == "1" else f" {e.unit}"
        rows.append(
            f"<tr><td>{html.escape(e.key)}</td><td class='rehab-twin-value'>{e.value:.4g}</td>"
            f"<td>{span}{html.escape(unit)}</td><td>{'' if told else '⚠'}</td></tr>"
        )
    s = fit.stats
    fits = "; ".join(f"joint {j + 1}: RMS {s.rms[j]:.3g} N·m, R² {s.r2[j]:.4f}" for j in range(2))
    notes = [*fit.warnings, *(b.describe() for b in fit.bursts)]
    return (
        "<div id='rehab-twin' style='font-size:12px'>"
        "<table><tr><th>parameter</th><th>estimate</th><th>95 % interval</th><th></th></tr>"
        + "".join(rows)
        + f"</table><p>{html.escape(fits)}</p>"
        + "".join(f"<p>⚠ {html.escape(n)}</p>" for n in notes)
        + "</div>"
    )


def _overlay(fit: TwinFit, recording: Recording) -> Any:
    """Recorded interaction torque against the twin's, joint by joint, over the repetitions."""
    import numpy as np
    import plotly.graph_objects as go

    t, offset = [], 0.0
    for rep in recording.repetitions:
        t.append(rep.t + offset)
        offset += float(rep.t[-1]) + (float(rep.t[1] - rep.t[0]) if rep.t.size > 1 else 0.0)
    tt = np.concatenate(t)
    rec = np.concatenate([r.F for r in recording.repetitions])
    model = np.concatenate(fit.model)
    fig = go.Figure()
    dashed = {"color": "#333333", "width": 1, "dash": "dash"}
    for j, colour in enumerate(("#1f77b4", "#ff7f0e")):
        fig.add_trace(go.Scatter(x=tt, y=rec[:, j], name=f"recorded F{j + 1}",
                                 line={"color": colour, "width": 1}))  # fmt: skip
        fig.add_trace(go.Scatter(x=tt, y=model[:, j], name=f"twin F{j + 1}",
                                 line=dashed))  # fmt: skip
    fig.update_layout(
        margin={"l": 40, "r": 10, "t": 10, "b": 30}, height=260, template="plotly_white",
        xaxis_title="time over the repetitions [s]", yaxis_title="interaction torque [N·m]",
    )  # fmt: skip
    return fig


class TwinPanel:
    """The widgets and callbacks of the *Patient twin* folder of one tab (module docstring).

    Args:
        client: The tab's viser client.
        state: The tab's session (its config is the twin's fixed parts).
        notes: The tab's notification slot.
        guard: Runs the folder's buttons.
        saved: The saved session of an id (refreshing the list when it has gone).
        selected: The id picked in *Saved session*.
        put_on_screen: Puts a session on screen as a loaded one is.
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        state: SessionState,
        notes: Notifier,
        guard: Guard,
        *,
        saved: Callable[[int | None], SavedSession],
        selected: Callable[[], int | None],
        put_on_screen: Callable[[SavedSession], None],
    ) -> None:
        self.client = client
        self.state = state
        self._notes = notes
        self._saved = saved
        self._selected = selected
        self._put_on_screen = put_on_screen
        self.fit: TwinFit | None = None
        gui = client.gui
        with gui.add_folder("Patient twin", expand_by_default=False) as self.folder:
            self.per_repetition = gui.add_checkbox("Per repetition", initial_value=False)
            self.fit_button = gui.add_button("Fit a twin", icon=viser.Icon.USER_SEARCH)
            self.table = gui.add_html("<p style='font-size:12px'>Pick a saved recording.</p>")
            self.open_button = gui.add_button(
                "Open twin in player", icon=viser.Icon.PLAYER_PLAY, disabled=True
            )
        self.plot: Any = None
        self.fit_button.on_click(guard.on_event(lambda: self.fit_selected()))
        self.open_button.on_click(guard.on_event(lambda: self.open_twin()))

    def fit_selected(self) -> TwinFit:
        """Fit a twin to the recording picked in *Saved session* and show it."""
        from rehab_dashboard.library.twin import fit_twin

        saved = self._saved(self._selected())
        if saved.recording is None:
            raise StoreError(f"{saved.name!r} is a simulated session: pick a recording")
        fit = fit_twin(
            saved.recording, self.state.config, per_repetition=bool(self.per_repetition.value)
        )
        self.fit = fit
        self.table.content = estimates_html(fit)
        figure = _overlay(fit, saved.recording)
        if self.plot is None:
            with self.folder:
                self.plot = self.client.gui.add_plotly(figure, aspect=1.6)
        else:
            self.plot.figure = figure
        self.open_button.disabled = False
        told = len(fit.identifiable)
        self._notes.say(
            "Twin fitted",
            f"{saved.name!r}: {told} of {len(fit.keys)} parameters told by the recording"
            + (f"; {len(fit.warnings)} warning(s)" if fit.warnings else ""),
        )
        return fit

    def open_twin(self) -> None:
        """Load the twin's config into the dashboard (player, plots, controllers)."""
        if self.fit is None:
            raise StoreError("fit a twin first")
        twin = self.fit.session()
        self._put_on_screen(twin)
        self._notes.say("Twin opened", f"{twin.name!r} is on screen.")
