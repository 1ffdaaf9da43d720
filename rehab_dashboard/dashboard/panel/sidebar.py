"""One client's dashboard: the sidebar, the plots panel and the 3D view, wired to its session.

Layout (per browser tab, built on the client's own GUI and scene, so tabs never share state):

* the main panel: a status line, the *Session* folder (iteration, play/pause, speed, time), and
  tabs *Patient*, *Controller*, *Fuzzy rules* (and any extension tab, e.g. *Sessions*);
* a *Plots* panel docked on the right (:class:`~rehab_dashboard.dashboard.panel.plots.PlotsPanel`):
  the selected iteration over time (uPlot), and the convergence panel over the iterations;
* the 3D view (:class:`~rehab_dashboard.dashboard.scene.arm.ArmScene`).

Edits go to :class:`~rehab_dashboard.dashboard.session.SessionState`, which recomputes off the GUI
thread; its outcome comes back here and redraws plots and scene together. A refused value is put
back in its widget with a notification naming the key, the text typed and the allowed range. A
run that diverges or fails keeps the last good result on screen and *rolls the fields back* to
its config: the fields always describe the result on screen (a line under the status names that
config). A summary card above the plots reads the iteration on screen (:mod:`.summary`).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Sequence

import viser

from rehab_dashboard.core.config import SCENARIOS, Config
from rehab_dashboard.core.recovery import fuzzy_terms
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.dashboard.panel.bindings import Bindings
from rehab_dashboard.dashboard.panel.controls import (
    build_controller_tab,
    build_patient_tab,
    runs_shown,
)
from rehab_dashboard.dashboard.panel.edits import Edits
from rehab_dashboard.dashboard.panel.exports import send_view_png
from rehab_dashboard.dashboard.panel.extensions import ExtensionTab, add_extensions
from rehab_dashboard.dashboard.panel.feedback import Feedback
from rehab_dashboard.dashboard.panel.files import ModelFiles
from rehab_dashboard.dashboard.panel.howto import add_howto
from rehab_dashboard.dashboard.panel.later import PLOTLY_AFTER_S, LaterPlots
from rehab_dashboard.dashboard.panel.notices import Guard, Notifier
from rehab_dashboard.dashboard.panel.playback import OnScreen, Playback
from rehab_dashboard.dashboard.panel.player import Player
from rehab_dashboard.dashboard.panel.plots import PlotsPanel
from rehab_dashboard.dashboard.panel.rules import RuleEditor
from rehab_dashboard.dashboard.panel.status import outcome_status_html, status_html
from rehab_dashboard.dashboard.panel.summary import config_line, result_line, summary_html
from rehab_dashboard.dashboard.panel.surface_due import SurfaceDue
from rehab_dashboard.dashboard.scene.arm import ArmScene
from rehab_dashboard.dashboard.server.guards import closing_ok
from rehab_dashboard.dashboard.session import Outcome, SessionState
from rehab_dashboard.library.replay import judged_run, played_period
from rehab_dashboard.library.scenarios import scenario_config

__all__ = ["BUSY_AFTER_S", "DashboardGui", "ExtensionTab"]

log = logging.getLogger(__name__)

BUSY_AFTER_S = 0.25
"""A recompute running longer than this shows "computing…" in the status line."""


def _drawn(config: Config) -> tuple[object, str]:  # what the membership figures draw
    return fuzzy_terms(config.fuzzy), config.fuzzy.system


class DashboardGui:
    """The dashboard of one client (see the module docstring).

    Composed of parts that are handed what they need: :class:`~.feedback.Feedback` (what is
    said), :class:`~.playback.Playback` (motion and cursor), :class:`~.files.ModelFiles` (.fis
    and URDF files); every callback runs in :attr:`guard`, which says in :attr:`notes` (the
    tab's one notification slot, shared with the extension tabs) what it raised.
    """

    def __init__(
        self,
        client: viser.ClientHandle,
        state: SessionState,
        *,
        start: Config,
        presets: Sequence[str] = SCENARIOS,
        extensions: Sequence[ExtensionTab] = (),
        plotly_after_s: float = PLOTLY_AFTER_S,
    ) -> None:
        self.client = client
        self.state = state
        self._start = start
        self._lock = threading.RLock()
        self._rendered = 0
        self.screen = OnScreen()
        """What is on screen: the result and the controllers drawn."""
        self._outcome: Outcome | None = None
        self._closed = False
        self.defer: Callable[[Callable[[], None]], object] | None = None
        """Where the second part of a result (surface, scene) runs; None: at once, on the thread
        that drew the first. A classroom queues it behind the other followers' first parts, so
        every follower's status and plots arrive before any tab's scene is drawn."""
        self.notes = Notifier(client)
        """The tab's one notification slot (the extension tabs are handed it too)."""
        self.guard = Guard(self.notes, name=f"client {client.client_id}")
        """Runs every callback of the sidebar: what one raises is said once, never fatal."""
        guard = self.guard
        self._busy_timer: threading.Timer | None = None
        gui = client.gui
        config = state.config
        presets = tuple(presets) if start.scenario in presets else (start.scenario, *presets)
        self._presets = presets

        self.status = gui.add_html(status_html("computing…", "busy"))
        self.config_note = gui.add_html(config_line(None, start))
        with gui.add_folder("Session", expand_by_default=True):
            self.player = Player(
                gui,
                iterations=config.session.iterations,
                on_iteration=lambda k: self.playback.iteration_changed(k),
                on_time=lambda t, playing: self.playback.time_changed(t, playing),
                guard=guard,
            )
            self.view_png = gui.add_button(
                "Save 3D view as PNG",
                icon=viser.Icon.CAMERA,
                hint="The 3D view as it is now (this camera, this moment) as a PNG picture.",
            )
        self.howto = add_howto(gui)
        self.bindings = Bindings(lambda *edit: self.edits.edit(*edit), guard=guard)
        self.feedback = Feedback(self.notes, self.status, self.bindings)
        """The notification slot, the refusal lines, one notification per edit."""
        self.edits = Edits(state, self.bindings, self.feedback, self._config_changed)
        """What an edit does (tried, refused or accepted)."""
        self.surface_due = SurfaceDue(self._draw_surface)
        self.tabs = gui.add_tab_group()
        with self.tabs.add_tab("Patient"):
            self.preset = build_patient_tab(gui, self.bindings, config, presets=presets)
            self.urdf_upload = gui.add_upload_button(
                "Open robot URDF", icon=viser.Icon.UPLOAD, hint="a two-link arm (robot.urdf)"
            )
            self.reset_preset = gui.add_button(
                "Reset to preset",
                hint="load the selected preset again (undoes every edit)",
                order=self.preset.order + 0.5,
            )
        with self.tabs.add_tab("Controller"):
            self.show = build_controller_tab(gui, self.bindings, config)
        with self.tabs.add_tab("Fuzzy rules") as rules_tab:
            self.rules = RuleEditor(gui, self.bindings, config, guard=guard)
        self.later = LaterPlots(
            self._lock,
            guard=guard,
            after_s=plotly_after_s,
            context=lambda: closing_ok(client),
            closed=lambda: self._closed,
        )
        """The plotly figures, added after the first result (:mod:`.later`)."""
        self.panel = gui.add_panel()
        self.panel.dock_right()
        self.panel.set_width(500)
        plots_tab = self.panel.add_tab("Plots")
        self.extensions = add_extensions(
            extensions, client, state, self.tabs, self.notes, panel=self.panel, later=self.later
        )
        """What the extension tabs' ``add_tab`` returned, in order (:mod:`.extensions`)."""

        self.scene = ArmScene(client.scene, config.robot)
        self._terms_drawn = _drawn(config)
        self.files = ModelFiles(
            client,
            state,
            start,
            rules=self.rules,
            urdf_upload=self.urdf_upload,
            bindings=self.bindings,
            scene=self.scene,
            lock=self._lock,
            guard=guard,
            refuse=lambda message: self.feedback.refused(message, ()),
            edit=self.edits.edit,
            config_changed=lambda cfg: self._config_changed(cfg, rules_changed=False),
        )
        """*Download .fis*, *Open .fis*, *Open robot URDF* and the robot drawn."""
        self.files.follow_urdf(config)
        controllers = self.screen.controllers
        with plots_tab:
            self.summary = gui.add_html(summary_html(None, 1, controllers))
        self.plots = PlotsPanel(client, plots_tab, guard=guard, controllers=controllers)
        self.playback = Playback(
            client,
            self._lock,
            self.screen,
            scene=self.scene,
            plots=self.plots,
            player=self.player,
            render_rules=self._render_rules,
            render_surface=self._render_surface,
        )
        """The motion of the iteration on screen and the traces' cursor."""
        self.later.adders.insert(0, lambda: self._add_rule_plots(rules_tab))

        self.preset.on_update(guard.on_event(self._preset_changed))
        self.reset_preset.on_click(guard.on_event(self._reset_to_preset))
        self.show.on_update(guard.on_event(self._show_changed))
        self.rules.reset.on_click(guard.on_event(self._reset_rules))
        self.view_png.on_click(guard.on_event(lambda: send_view_png(client)))
        state.on_outcome(self._on_outcome)
        state.on_busy(self._on_busy)
        state.on_config(self._on_config)
        last = state.outcome
        if last is not None:
            self._on_outcome(last)

    # -- reading (tests, extensions) --------------------------------------------------------
    @property
    def shown(self) -> SessionResult | None:
        """The result on screen."""
        return self.screen.shown

    @property
    def plots_added(self) -> bool:
        """Whether the plotly figures have been added (:mod:`.later`)."""
        return self.later.done

    @property
    def status_text(self) -> str:
        """The status line's HTML."""
        return str(self.status.content)

    def close(self) -> None:
        """Stop playback and detach from the session."""
        self._closed = True
        self.feedback.close()
        self.later.cancel()
        self.surface_due.cancel()
        self.bindings.cancel()
        if self._busy_timer is not None:
            self._busy_timer.cancel()
        self.player.close()

    # -- edits ------------------------------------------------------------------------------
    def _config_changed(self, config: Config, *, rules_changed: bool) -> None:
        """Follow an accepted config in the widgets that depend on it.

        The control surface is redrawn only when the fuzzy system changed, at once or with the
        session's new path (:mod:`.surface_due`); after any other edit the recompute's result
        redraws it. The figures are sent at once: viser otherwise holds messages for its next
        window."""
        self.files.follow_urdf(config)
        terms = _drawn(config)
        if (rules_changed or terms != self._terms_drawn) and self.rules.surface is not None:
            with self._lock, self.client.atomic():  # the curves and the surface together
                if terms != self._terms_drawn:
                    self.rules.draw_terms(config.fuzzy)
                self._terms_drawn = terms
                self.surface_due.edited(wait=judged_run(self.screen.shown) is not None)
            self.client.flush()  # now, not a message window (1/60 s) later

    def _draw_surface(self) -> None:
        with self._lock, closing_ok(self.client), self.client.atomic():
            if not self._closed:
                self._render_surface()
        self.client.flush()

    def _on_config(self, config: Config) -> None:
        rules_changed = self.rules.rules != config.fuzzy.rules
        with self.client.atomic():  # the fields, the curves and the surface arrive together
            self.bindings.write_all(config)
            self.bindings.clear_refusals()
            if config.scenario in self._presets:
                with self.bindings.syncing():  # show where it came from; no reload
                    self.preset.value = config.scenario
            self._config_changed(config, rules_changed=rules_changed)
        self.client.flush()  # now, not a message window later

    def _preset_config(self) -> Config:
        name = str(self.preset.value)
        return scenario_config(name) if name in SCENARIOS else self._start

    def _preset_changed(self) -> None:
        if self.bindings.is_syncing:
            return
        self.state.load(self._preset_config())

    def _reset_to_preset(self) -> None:
        self.state.load(self._preset_config())

    def _reset_rules(self) -> None:
        self.rules.show_defaults()
        self.edits.edit(self.rules.control.read(), self.rules.control)

    def _show_changed(self) -> None:
        with self._lock:
            self.screen.controllers = runs_shown(self.screen.shown, str(self.show.value))
            if self._outcome is not None:
                self.status.content = outcome_status_html(self._outcome, self.screen.controllers)
            self._render_all()

    # -- results ----------------------------------------------------------------------------
    def _on_busy(self, busy: bool) -> None:
        # Say "computing…" only when a recompute takes a while: a quick one would just send an
        # extra message ahead of its result.
        if self._busy_timer is not None:
            self._busy_timer.cancel()
            self._busy_timer = None
        if busy and not self._closed:
            shown_then = self._rendered
            self._busy_timer = threading.Timer(BUSY_AFTER_S, self._show_busy, args=(shown_then,))
            self._busy_timer.daemon = True
            self._busy_timer.start()

    def _show_busy(self, shown_then: int) -> None:
        # Under the lock, and only if no result arrived since the timer started: a late timer
        # must never cover the status of the result that ended the computation.
        # Its client may have gone before the dashboard closed this GUI, as in _on_outcome.
        with self._lock, closing_ok(self.client):
            if self.state.busy and not self._closed and self._rendered == shown_then:
                self.status.content = status_html("computing…", "busy")

    def _on_outcome(self, outcome: Outcome) -> None:
        # A result may finish while its client disconnects (before the dashboard closes this
        # GUI): writes into the closed connection are then expected, not a fault.
        with self._lock, closing_ok(self.client):
            if outcome.generation <= self._rendered or self._closed:
                return
            self._rendered = outcome.generation
            self.screen.shown = outcome.shown
            self.screen.controllers = runs_shown(outcome.shown, str(self.show.value))
            self.show.disabled = self.screen.controllers == ("recorded",)  # a log: no controllers
            if self.surface_due.take():  # a fuzzy edit's surface with this path, ahead of all
                self._draw_surface()
            with self.client.atomic():  # status, traces and convergence arrive together
                self._outcome = outcome
                if outcome.rolled_back and not self.bindings.pending:  # a half-typed value is
                    self.bindings.write_all(self.state.config)  # put back once typing pauses
                self.feedback.result(outcome)
                shown = self.screen.shown
                if shown is not None:
                    self.player.set_iterations(shown.config.session.iterations)
                    self.player.set_period(played_period(shown))
                self._render_plots()
                # last: a status that says "done" is never ahead of the plots it speaks for
                self.status.content = outcome_status_html(outcome, self.screen.controllers)
        if self.defer is None:
            self._draw_scene(outcome.generation)
        else:
            self.defer(lambda: self._draw_scene(outcome.generation))

    def _draw_scene(self, generation: int) -> None:
        """The second part of a result on screen: the control surface in a window of its own,
        then the 3D scene (skipped when a newer result came meanwhile: it draws its own)."""
        with self._lock, closing_ok(self.client):
            if generation != self._rendered or self._closed:
                return
            shown = self.screen.shown
            self.playback.surface_between_windows()
            with self.client.atomic():
                if shown is not None:
                    self.scene.set_robot(shown.config.robot)
                self.playback.set_motion()
        self.later.result_sent()

    def _add_rule_plots(self, tab: viser.GuiTabHandle) -> None:
        with self._lock:  # LaterPlots runs its adders without the sidebar's lock
            self._add_rule_plots_locked(tab)

    def _add_rule_plots_locked(self, tab: viser.GuiTabHandle) -> None:
        config = self.state.config
        self.rules.add_plots(self.client.gui, tab, config, self.screen.shown, self.player.k)
        self._terms_drawn = _drawn(config)

    def _render_all(self) -> None:
        with self.client.atomic():
            self._render_plots()
        self.playback.surface_between_windows()
        self.playback.set_motion()

    def _render_plots(self) -> None:
        shown = self.screen.shown
        self.plots.show(shown, self.player.k, self.screen.controllers, self.player.t)
        self._render_rules()
        self.config_note.content = result_line(shown, self._base_config(shown))

    def _base_config(self, shown: SessionResult | None) -> Config:
        """The preset a result's config is compared with (the start config for a file)."""
        name = shown.config.scenario if shown is not None else ""
        return scenario_config(name) if name in SCENARIOS else self._start

    def _render_rules(self) -> None:
        """The rule table and the summary card (the control surface: :meth:`_render_surface`)."""
        k = self.player.k
        cfg = self.state.config
        shown = self.screen.shown
        self.rules.render(cfg.fuzzy.rules, shown, k, cfg.fuzzy, surface=False)
        self.summary.content = summary_html(shown, k, self.screen.controllers)

    def _render_surface(self) -> None:
        """The control surface with the session's path (a plotly figure: sent after the
        traces, which need not wait for the page to redraw it)."""
        cfg = self.state.config
        self.rules.render_surface(cfg.fuzzy.rules, self.screen.shown, self.player.k, cfg.fuzzy)
