"""The Fuzzy rules tab: the 5×5 rule table, edited where it is shown, and the fuzzy system's plots.

viser has no table widget, so the table is drawn twice, one above the other: a coloured HTML table
(rows ΔTTR NB → PB, columns ΔF̄ NB → PB) with each rule's firing strength after the selected
iteration, and right under it one row of five buttons per ΔTTR level, each button showing its
cell's Δε. A click on a button selects that cell (outlined in the table); a click in the *Set*
row below changes it: two clicks per cell. Below: the control surface with the session's numbered
path, a reset to the default table, .fis download and upload, and the membership functions.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import plotly.graph_objects as go
import viser

from rehab_dashboard.core.config import DEFAULT_RULES, Config
from rehab_dashboard.core.config.fuzzy_system import FuzzySystem
from rehab_dashboard.core.recovery import LABELS, firing_strengths, fuzzy_terms
from rehab_dashboard.core.recovery.general import rule_strengths
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.dashboard.panel.controls import Bindings, Control
from rehab_dashboard.dashboard.panel.notices import Guard
from rehab_dashboard.dashboard.panel.rules_edit import SystemRules
from rehab_dashboard.dashboard.panel.rules_system import system_line, system_table_html
from rehab_dashboard.dashboard.panel.terms_edit import TermsEditor
from rehab_dashboard.library.replay import judged_run
from rehab_dashboard.reporting.figures import PLOT_CONFIG, membership_figure, surface_figure
from rehab_dashboard.reporting.figures.system import loaded_system, variable_figure
from rehab_dashboard.reporting.style import LABEL_COLOURS, LABEL_TEXT

__all__ = [
    "PLOT_CONFIG",
    "RuleEditor",
    "cell_label",
    "cell_option",
    "rule_table_html",
]


def cell_label(row: str, col: str) -> str:
    """How rule (ΔTTR = row, ΔF̄ = col) is named on screen."""
    return f"ΔTTR {row} · ΔF̄ {col}"


def cell_option(label: str, col: int) -> str:
    """The text of column ``col``'s button in a row: the cell's label, made unique within the row
    by ``col`` zero-width spaces (a button group needs distinct options)."""
    return label + "\u200b" * col


def rule_table_html(
    rules: Sequence[str],
    strengths: np.ndarray | None = None,
    selected: tuple[int, int] | None = None,
) -> str:
    """The rule table as HTML: rows ΔTTR NB → PB, columns ΔF̄ NB → PB; cells that fired after
    the selected iteration show their firing strength, the cell being edited is outlined."""
    head = "".join(f"<th style='padding:2px 4px'>{c}</th>" for c in LABELS)
    rows = []
    for i, row in enumerate(LABELS):
        cells = []
        for j in range(5):
            label = rules[5 * i + j]
            mu = float(strengths[i, j]) if strengths is not None else 0.0
            border = f"2px solid rgba(0,0,0,{min(1.0, 0.25 + mu):.2f})" if mu > 0.05 else "none"
            if selected == (i, j):
                border = "3px solid #ffb300"
            note = f"<div style='font-size:11px'>μ {mu:.2f}</div>" if mu > 0.05 else ""
            cells.append(
                f"<td style='background:{LABEL_COLOURS[label]};color:{LABEL_TEXT[label]};"
                f"text-align:center;padding:3px 2px;outline:{border};outline-offset:-2px'>"
                f"{label}{note}</td>"
            )
        rows.append(
            f"<tr><th style='padding:2px 4px;text-align:right'>{row}</th>{''.join(cells)}</tr>"
        )
    return (
        "<div id='rehab-rules' style='font-size:12px'>"
        "<div style='margin-bottom:2px'>Δε per rule: rows ΔTTR (movement), columns ΔF̄ (force)."
        " Click a cell's button below, then a label in <i>Set</i>.</div>"
        "<table style='border-collapse:separate;border-spacing:2px;width:97%;"
        "table-layout:fixed'>"
        f"<tr><th style='font-size:11px'>ΔTTR\\<wbr>ΔF̄</th>{head}</tr>{''.join(rows)}</table></div>"
    )


_EMPTY = go.Figure()
"""What a hidden figure holds until it is drawn."""


def _sugeno_outputs(system: FuzzySystem) -> str:
    """A Sugeno output's terms (constants and planes: no curve over its range), in words."""
    if system.type == "mamdani":
        return ""
    terms = ", ".join(f"{t.name} {t.kind}" for t in system.output.terms)
    return f" Output {system.output.name}: {terms}."


_DESIGN_TERMS = "Membership functions: five Gaussian terms per variable; neighbours cross at μ = ½."


_SYSTEM_HINT = (
    "Edit: click a cell's button in Edit rules, then a term in Then (— removes the rule); "
    "Weight and AND / OR change the selected rule."
)


class RuleEditor:
    """The widgets of the Fuzzy rules tab."""

    def __init__(
        self, gui: viser.GuiApi, bindings: Bindings, config: Config, *, guard: Guard
    ) -> None:
        """The tab's widgets on ``gui``, bound in ``bindings``, showing ``config``'s rules;
        ``guard`` runs the cells' and the *Set* row's callbacks."""
        self._bindings = bindings
        self._lock = threading.Lock()
        self._rules = list(config.fuzzy.rules)
        self._strengths: np.ndarray | None = None
        self._rule_strengths: np.ndarray | None = None
        """A general system's rules' firing strengths after the selected iteration."""
        self.system: FuzzySystem | None = None
        """The general system the config runs (``fuzzy.system``), shown instead of the 5×5
        table; None when the 5×5 table runs."""
        self.selected = (2, 2)
        """(row, column) of the cell being edited (ΔTTR ZE, ΔF̄ ZE at first)."""
        self.table = gui.add_html(rule_table_html(self._rules, selected=self.selected))
        self.system_rules = SystemRules(
            gui, bindings, guard=guard, selected_changed=lambda _cell: self._system_selected()
        )
        """The buttons that edit a general system's N×M table (shown with one)."""
        self.rows: list[Any] = []
        """One button group per ΔTTR level; its buttons are the cells (:func:`cell_option`)."""
        for i, row in enumerate(LABELS):
            group = gui.add_button_group(
                f"ΔTTR {row}", options=self._row_options(i), hint=f"ΔF̄ {' '.join(LABELS)}"
            )
            group.on_click(guard.on_event(self._row_clicked(i)))
            self.rows.append(group)
        self.setter: Any = gui.add_button_group(
            "Set", options=LABELS, hint="the Δε label of the cell outlined in the table"
        )
        self.setter.on_click(guard.on_event(lambda: self._set(str(self.setter.value))))
        self.editing = gui.add_markdown(self._editing_text())
        self.reset = gui.add_button("Reset rules to default", hint="the design's default table")
        self.fis_download = gui.add_button(
            "Download .fis", icon=viser.Icon.DOWNLOAD, hint="the system as a MATLAB .fis file"
        )
        self.fis_upload = gui.add_upload_button(
            "Open .fis", icon=viser.Icon.UPLOAD, hint="rules and terms from a MATLAB .fis file"
        )
        self._end = gui.add_markdown(_DESIGN_TERMS)
        self.terms = TermsEditor(
            gui, bindings, guard=guard, followed=self._followed, selected=self._term_selected
        )
        """The fields that edit a general system's terms (shown with one, under its curves)."""
        self.surface: Any = None
        self.membership: Any = None
        """The 5×5 table's membership functions (hidden while a general system runs)."""
        self.variables: list[Any] = []
        """A general system's variables' terms, one figure each (input 1, input 2, a Mamdani
        output), so that an edit of one variable redraws only its figure."""
        self._drawn: list[object] = []
        self._draw_lock = threading.Lock()
        self.control: Control = bindings.add([], self._read, self._write)
        bindings.by_key["fuzzy.rules"] = self.setter
        self._follow_system(loaded_system(config.fuzzy))

    def _follow_system(self, system: FuzzySystem | None) -> None:
        """Show ``system``'s rules (or, for None, the 5×5 table and its buttons); call with the
        lock held or before the tab is shown."""
        if system == self.system:
            return
        self.system = system
        self._rule_strengths = None
        self.system_rules.show(system)
        self.terms.show(system)
        for handle in (*self.rows, self.setter, self.editing):
            handle.visible = system is None
        self._end.content = (
            _DESIGN_TERMS
            if system is None
            else f"Membership functions of {system_line(system)}, on each variable's range."
            + _sugeno_outputs(system)
        )
        self._redraw_table()

    def _followed(self, system: FuzzySystem | None) -> None:
        with self._lock:
            self._follow_system(system)

    def _row_options(self, i: int) -> tuple[str, ...]:
        return tuple(cell_option(self._rules[5 * i + j], j) for j in range(5))

    def _editing_text(self) -> str:
        i, j = self.selected
        return f"Editing **{cell_label(LABELS[i], LABELS[j])}** = {self._rules[5 * i + j]}"

    def _row_clicked(self, i: int) -> Callable[[], None]:
        return lambda: self._picked(i)

    def _picked(self, i: int) -> None:
        option = str(self.rows[i].value)
        j = len(option) - len(option.rstrip("\u200b"))
        self.select(i, j)

    def select(self, i: int, j: int) -> None:
        """Select cell (row ``i``, column ``j``) for the *Set* row."""
        with self._lock:
            self.selected = (i, j)
            self._redraw_table()

    def _set(self, label: str) -> None:
        if label not in LABELS:
            return
        with self._lock:
            i, j = self.selected
            if self._rules[5 * i + j] == label:
                return
            self._rules[5 * i + j] = label
            self._show_rows()
        self._bindings.submit(self.control)

    def set_cell(self, row: str, col: str, label: str) -> None:
        """What the two clicks do: select the cell (``row`` ΔTTR, ``col`` ΔF̄) and set it."""
        i, j = LABELS.index(row), LABELS.index(col)
        group: Any = self.rows[i]
        setter: Any = self.setter
        group.value = cell_option(self._rules[5 * i + j], j)
        setter.value = label

    def _show_rows(self) -> None:
        for i, group in enumerate(self.rows):
            options = self._row_options(i)
            if tuple(group.options) != options:
                group.options = options
        self._redraw_table()

    def _redraw_table(self) -> None:
        self.table.content = self._table_html()
        self.editing.content = self._editing_text()

    def _system_selected(self) -> None:
        with self._lock:
            self._redraw_table()

    def _table_html(self) -> str:
        if self.system is not None:
            return system_table_html(
                self.system, self.system_rules.selected, self._rule_strengths, hint=_SYSTEM_HINT
            )
        return rule_table_html(self._rules, self._strengths, self.selected)

    def add_plots(
        self,
        gui: viser.GuiApi,
        tab: viser.GuiTabHandle,
        config: Config,
        result: SessionResult | None = None,
        selected: int | None = None,
    ) -> None:
        """Add the control surface (below the reset button; with ``result``'s path and
        iteration ``selected``) and the membership functions (at the end) to ``tab``; separate
        so the page can show the widgets before plotly loads."""
        with tab:
            self.surface = gui.add_plotly(
                surface_figure(config.fuzzy.rules, result, selected=selected, terms=config.fuzzy),
                aspect=1.15,
                config=PLOT_CONFIG,
                order=self.reset.order + 0.5,
            )
            self.membership = gui.add_plotly(
                membership_figure(), aspect=0.9, config=PLOT_CONFIG, order=self._end.order + 0.5
            )
            self.variables = [
                gui.add_plotly(
                    _EMPTY,
                    aspect=0.6,
                    config=PLOT_CONFIG,
                    visible=False,
                    order=self._end.order + 0.5 + 0.1 * (v + 1),
                )
                for v in range(3)
            ]
        self._drawn = [None] * 4
        self.draw_terms(config.fuzzy)

    def draw_terms(self, terms: Any) -> None:
        """Draw the membership functions of ``terms`` (a config's ``fuzzy`` group): the 5×5
        table's figure, or a general system's variables one figure each, the term being edited
        drawn wide; only a figure whose curves changed is sent again."""
        self._draw_terms(loaded_system(terms), terms)

    def _term_selected(self) -> None:
        if self.terms.system is not None:
            self._draw_terms(self.terms.system, None)

    def _draw_terms(self, system: FuzzySystem | None, terms: Any) -> None:
        if self.membership is None:
            return
        with self._draw_lock:
            # for each figure (the 5×5 one, then the variables'): what it draws, and how, or None
            wanted: list[tuple[object, Callable[[], Any]] | None] = [None] * 4
            if system is None:
                wanted[0] = (fuzzy_terms(terms), functools.partial(membership_figure, terms))
            else:
                picked_v, picked_t = self.terms.selected
                variables = [*system.inputs, system.output][: 3 if system.type == "mamdani" else 2]
                for v, var in enumerate(variables):
                    sel = picked_t if v == picked_v else None
                    wanted[v + 1] = ((var, sel), functools.partial(variable_figure, system, v, sel))
            for k, handle in enumerate([self.membership, *self.variables]):
                want = wanted[k]
                if want is not None and self._drawn[k] != want[0]:
                    handle.figure = want[1]()
                    self._drawn[k] = want[0]
                if handle.visible != (want is not None):
                    handle.visible = want is not None

    @property
    def rules(self) -> tuple[str, ...]:
        """The table the buttons show, row-major."""
        with self._lock:
            return tuple(self._rules)

    def _read(self) -> dict[str, Any]:
        # The 5×5 table's values run only without a general system: editing them (or the reset
        # to the default table) leaves one loaded.
        return {"fuzzy.rules": list(self.rules), "fuzzy.system": ""}

    def _write(self, config: Config) -> None:
        with self._lock:
            self._rules = list(config.fuzzy.rules)
            self._follow_system(loaded_system(config.fuzzy))
            self._show_rows()

    def show_defaults(self) -> None:
        """Put the default table in the buttons, without edits."""
        with self._lock:
            self._rules = list(DEFAULT_RULES)
            self._show_rows()

    def render(
        self,
        rules: Sequence[str],
        result: SessionResult | None,
        selected: int | None,
        terms: Any = None,
        *,
        surface: bool = True,
    ) -> None:
        """Redraw the table (with the selected iteration's firing strengths) and, unless
        ``surface`` is False, the surface (``terms``: the config's ``fuzzy`` group; see
        :meth:`render_surface`)."""
        strengths = mu = None
        system = loaded_system(terms)
        run = judged_run(result)  # ILIC's adapted iterations, or a recording's repetitions
        if run is not None and selected is not None and 2 <= selected <= len(run.iterations):
            m = run.metrics[selected - 1]
            if system is None:
                strengths = firing_strengths(m.x_t, m.x_f, terms=terms)
            else:  # the inputs the session gave the system, clipped to its ranges
                mu = rule_strengths(system, m.x_t, m.x_f)
        with self._lock:
            self._strengths = strengths
            self._follow_system(system)
            self._rule_strengths = mu
            self.table.content = (
                self._table_html()
                if self.system is not None
                else rule_table_html(rules, strengths, self.selected)
            )
        if surface:
            self.render_surface(rules, result, selected, terms)

    def render_surface(
        self,
        rules: Sequence[str],
        result: SessionResult | None,
        selected: int | None,
        terms: Any = None,
    ) -> None:
        """Redraw the control surface with the session's path (a plotly figure: the page takes
        tens of milliseconds to redraw it, so the dashboard sends it after the traces)."""
        if self.surface is not None:
            self.surface.figure = surface_figure(rules, result, selected=selected, terms=terms)
