"""The *Cohort* tab of the dashboard: open a cohort directory, see the population, open a patient.

A cohort directory is what ``rehab-dashboard cohort SPEC --out DIR`` writes (see
:mod:`rehab_dashboard.library.cohort_run`). The tab shows its identity, the outcome distributions,
the
converged and diverged fractions and the TTR by recovery level (the report's figures,
:mod:`rehab_dashboard.reporting.cohort_report`), and a table of patients sorted by an outcome
(worst first).
*Open patient* rebuilds that patient's config from the spec and its index (patient i depends on
(seed, i) only, so nothing else needs storing) and loads it into the dashboard as a saved session
is loaded: the player, the plots and the 3D view show that patient's session.

A refusal (no cohort there, a patient out of range) leaves everything as it was and says why.
"""

from __future__ import annotations

import html
import threading
from pathlib import Path
from typing import Any

import pandas as pd
import plotly.graph_objects as go
import viser

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.controllers import CONTROLLER_SPECS
from rehab_dashboard.core.words import numbered
from rehab_dashboard.dashboard.panel.notices import Guard, Notifier
from rehab_dashboard.dashboard.session import SessionState
from rehab_dashboard.library.cohort import CohortSpec, patient_config
from rehab_dashboard.library.cohort_run import read_cohort
from rehab_dashboard.library.cohort_stats import run_summary
from rehab_dashboard.reporting.cohort_report import fractions_figure, outcome_figure, ttr_figure
from rehab_dashboard.reporting.figures import PLOT_CONFIG
from rehab_dashboard.reporting.style import run_name

__all__ = [
    "MAX_ROWS",
    "PLOT_CONFIG",
    "SORTS",
    "CohortTab",
    "add_cohort_tab",
    "patients_html",
]

MAX_ROWS = 40
"""Patients listed in the tab's table."""
_LAST = 1e9
"""The order of the patients' table in the *Population* tab: under the figures added later."""
_POINTER = (
    "<p class='rehab-cohort-pointer' style='font-size:12px;margin:2px 0'>The population's "
    "figures and the table of patients are drawn in the <b>Population</b> tab of the plots panel "
    "(right).</p>"
)
SORTS = {
    **{
        f"{run_name(name)} {words}, last k": (name, column)
        for name, spec in CONTROLLER_SPECS.items()
        for words, column in (
            ("torque error RMS", "force_rms_last"),
            *((("peak |τ|", "peak_torque_last"),) if spec.learns else ()),
        )
    },
    "patient index": ("", "patient"),
}
"""The *Sort patients by* options: (controller, column of the run summary); each controller's
torque error RMS and, for one that learns, its peak |τ|, named as everywhere else."""
_SMALL = {"height": None, "font": {"size": 12}, "margin": {"l": 56, "r": 12, "t": 84, "b": 40}}


def add_cohort_tab(
    client: viser.ClientHandle,
    state: SessionState,
    tabs: viser.GuiTabGroupHandle,
    notes: Notifier | None = None,
) -> CohortTab:
    """Add the *Cohort* tab to ``tabs`` for this client and its session state.

    Args:
        client: The browser tab's viser client.
        state: Its session.
        tabs: The sidebar's tab group.
        notes: The browser tab's notification slot (None: one of the tab's own).
    """
    with tabs.add_tab("Cohort"):
        return CohortTab(client, state, notes=notes)


def _identity(info: str) -> str:
    """The sidebar's line on the open cohort, for the top of the *Population* tab."""
    return info.replace("rehab-cohort-info", "rehab-cohort-id")


def _set(handle: Any, value: Any) -> None:
    """Set a widget's value (fires its callbacks in this thread)."""
    handle.value = value


def _empty(title: str) -> go.Figure:
    fig = go.Figure()
    fig.update_layout(title={"text": title, "font": {"size": 11}}, template="plotly_white",
                      **{k: v for k, v in _SMALL.items() if k != "height"})  # fmt: skip
    return fig


def patients_html(summary: pd.DataFrame, spec: CohortSpec, sort: str) -> str:
    """The first :data:`MAX_ROWS` patients sorted by ``sort`` (worst first), one row each."""
    controller, column = SORTS[sort]
    wide = summary.pivot(index="patient", columns="controller", values="force_rms_last")
    first = summary.drop_duplicates("patient").set_index("patient")
    keys = list(spec.keys)
    if column == "patient":
        order = first.index.to_list()
    else:
        picked = summary[summary["controller"] == controller].set_index("patient")[column]
        order = picked.sort_values(ascending=False, na_position="first").index.to_list()
    diverged = summary.groupby("patient")["diverged"].any()
    cell = "padding:2px 4px;border-bottom:1px solid #eee;text-align:right"
    span = f"rowspan='2' style='{cell};vertical-align:bottom'"
    head = (
        "".join(f"<th {span}>{html.escape(h).replace('.', '.<wbr>')}</th>" for h in ("#", *keys))
        + f"<th colspan='{len(spec.controllers)}' style='{cell};text-align:center'>torque error "
        f"RMS, last k [N·m]</th><th {span}>diverged</th></tr><tr>"
        + "".join(f"<th style='{cell}'>{html.escape(run_name(c))}</th>" for c in spec.controllers)
    )
    rows = []
    for i in order[:MAX_ROWS]:
        values = [str(i)]
        for key in keys:
            v = first.at[i, key]
            values.append(f"{v:.4g}" if isinstance(v, float) else str(v))
        for c in spec.controllers:
            v = wide.at[i, c] if c in wide.columns else float("nan")
            values.append("—" if pd.isna(v) else f"{v:.4f}")
        values.append("yes" if diverged.at[i] else "")
        rows.append(
            f"<tr data-patient='{i}'>"
            + "".join(f"<td style='{cell}'>{html.escape(v)}</td>" for v in values)
            + "</tr>"
        )
    more = len(order) - MAX_ROWS
    tail = f"<p style='font-size:11px'>… and {more} more.</p>" if more > 0 else ""
    return (
        "<div style='overflow-x:auto'><table id='rehab-cohort-patients' style='font-size:12px;"
        f"border-collapse:collapse;width:100%'><tr>{head}</tr>{''.join(rows)}</table></div>{tail}"
    )


class CohortTab:
    """The widgets and callbacks of one client's *Cohort* tab (see the module docstring).

    Args:
        client: The browser tab's viser client.
        state: Its session (a patient opened is loaded into it).
        notes: The browser tab's notification slot (None: one of the tab's own).
    """

    def __init__(
        self, client: viser.ClientHandle, state: SessionState, *, notes: Notifier | None = None
    ) -> None:
        self.client = client
        self.state = state
        self._lock = threading.RLock()
        self.notes = notes if notes is not None else Notifier(client)
        """The browser tab's notification slot."""
        self.guard = Guard(self.notes, lock=self._lock, name="cohort")
        """Runs every callback of the tab, one at a time."""
        self.spec: CohortSpec | None = None
        self.table: pd.DataFrame | None = None
        self.summary: pd.DataFrame | None = None
        self.directory: Path | None = None
        gui = client.gui
        with gui.add_folder("Open a cohort", expand_by_default=True):
            self.path = gui.add_text("Cohort directory", initial_value="")
            self.open_button = gui.add_button("Open cohort", icon=viser.Icon.FOLDER_OPEN)
            self.info = gui.add_html(
                "<p id='rehab-cohort-info' style='font-size:12px'>The directory a "
                "<code>rehab-dashboard cohort SPEC --out DIR</code> run wrote.</p>"
            )
        self._population: Any = gui.add_folder("Population", expand_by_default=True)
        self._wide: Any = None
        self.wide_info: Any = None
        """The cohort's identity at the top of the *Population* tab (:meth:`add_wide`)."""
        self.outcome_plot: viser.GuiPlotlyHandle | None = None
        self.fraction_plot: viser.GuiPlotlyHandle | None = None
        self.ttr_plot: viser.GuiPlotlyHandle | None = None
        """The population's plotly figures, added by :meth:`add_plots` (after the page has drawn
        its first result: plotly's 4.8 MB script need not hold up the page's load)."""
        self._figures: tuple[Any, Any, Any] = (
            _empty("outcomes"),
            _empty("converged and diverged"),
            _empty("TTR by recovery level"),
        )
        with gui.add_folder("Patients", expand_by_default=True):
            self.sort = gui.add_dropdown("Sort patients by", options=tuple(SORTS))
            self.patients = gui.add_html("")
            self.patient = gui.add_number("Patient", initial_value=0, min=0, step=1)
            self.open_patient_button = gui.add_button(
                "Open patient in player", icon=viser.Icon.PLAYER_PLAY
            )
        self._wire()

    def add_wide(self, panel: Any) -> None:
        """Draw the population in a *Population* tab of the plots panel: the cohort's identity,
        its figures (:meth:`add_plots`) and the table of patients, which need more room than
        the sidebar; the sidebar keeps the controls and says where they are."""
        with self._lock:
            gui = self.client.gui
            self._wide = panel.add_tab("Population", icon=viser.Icon.USERS)
            with self._wide:
                self.wide_info = gui.add_html(_identity(self.info.content))
                table = gui.add_html(self.patients.content, order=_LAST)
            self._population.visible = False  # its figures are in the tab
            self.patients.content = _POINTER
            self.patients, self._population = table, self._wide

    def add_plots(self) -> None:
        """Add the population's figures to the *Population* tab, or the sidebar's folder without
        one (the open cohort's, if one was opened before)."""
        with self._lock, self._population:
            gui = self.client.gui
            outcome, fractions, ttr = self._figures
            self.outcome_plot = gui.add_plotly(outcome, aspect=1.5, config=PLOT_CONFIG)
            self.fraction_plot = gui.add_plotly(fractions, aspect=1.8, config=PLOT_CONFIG)
            self.ttr_plot = gui.add_plotly(ttr, aspect=1.5, config=PLOT_CONFIG)

    @property
    def notifications(self) -> list[tuple[str, str]]:
        """``(title, body)`` of every notification shown in the browser tab (tests, logs)."""
        return self.notes.said

    def _wire(self) -> None:
        on = self.guard.on_event
        self.open_button.on_click(on(lambda: self.open(self.path.value)))
        self.sort.on_update(on(lambda: self._redraw_patients()))
        self.open_patient_button.on_click(on(lambda: self.open_patient(int(self.patient.value))))

    def open(self, directory: str | Path) -> CohortSpec:
        """Read a finished cohort directory and draw its population."""
        text = str(directory).strip()
        if not text:
            raise ConfigError("Cohort directory: type the directory of a cohort run")
        path = Path(text).expanduser()
        spec, table = read_cohort(path)
        summary = run_summary(table, spec)
        outcome = outcome_figure(summary, spec, stacked=True)
        fractions = fractions_figure(summary, spec)
        ttr = ttr_figure(table, spec, stacked=True)
        for fig in (outcome, fractions, ttr):
            fig.update_layout(**{k: v for k, v in _SMALL.items()})
        self.spec, self.table, self.summary, self.directory = spec, table, summary, path
        self._figures = (outcome, fractions, ttr)
        for handle, fig in zip(
            (self.outcome_plot, self.fraction_plot, self.ttr_plot), self._figures, strict=True
        ):
            if handle is not None:  # else add_plots draws it
                handle.figure = fig
        vary = ", ".join(v.key for v in spec.vary) or "nothing"
        self.info.content = (
            f"<p id='rehab-cohort-info' style='font-size:12px'><b>{html.escape(spec.name)}</b>: "
            f"{numbered(spec.patients, 'patient')}, {numbered(spec.iterations, 'iteration')}, "
            f"seed {spec.seed}; "
            f"varied: {html.escape(vary)}.</p>"
        )
        if self.wide_info is not None:
            self.wide_info.content = self.info.content.replace(
                "rehab-cohort-info", "rehab-cohort-id"
            )
        self.patient.max = spec.patients - 1
        self._redraw_patients()
        self.notes.say(
            "Cohort opened", f"{spec.name}: {numbered(spec.patients, 'patient')} from {path}."
        )
        return spec

    def _redraw_patients(self) -> None:
        if self.summary is None or self.spec is None:
            return
        sort = self.sort.value
        self.patients.content = patients_html(self.summary, self.spec, sort)
        controller, column = SORTS[sort]
        if column != "patient":
            picked = self.summary[self.summary["controller"] == controller]
            if len(picked):
                worst = picked.sort_values(column, ascending=False, na_position="first")
                _set(self.patient, int(worst["patient"].iloc[0]))

    def open_patient(self, index: int) -> Config:
        """Load patient ``index`` of the open cohort into the dashboard's player."""
        if self.spec is None:
            raise ConfigError("Patient: open a cohort first")
        if not 0 <= index < self.spec.patients:
            raise ConfigError(
                f"Patient: {index} is out of range; allowed: [0, {self.spec.patients - 1}]"
            )
        cfg = patient_config(self.spec, index)
        self.state.load(cfg)
        self.notes.say("Patient opened", f"{cfg.scenario} is on screen.")
        return cfg
