"""The N×M rule table of a general system, edited where it is shown (design section 9).

As the 5×5 editor does (:mod:`.rules`), one row of buttons per term of input 1, a button per term
of input 2 showing that cell's consequent (``·``: no rule); a click selects the cell (outlined in
the table), a click in *Then* sets its consequent (``—`` removes its rule; a consequent on an
empty cell adds an AND rule of weight 1). *Weight* and *AND / OR* change the selected cell's
rule. Every change is a new ``fuzzy.system`` given to the sidebar's edit, so it is checked,
refused out loud or recomputed as any other edit.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Callable
from typing import Any

import viser

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.config.fuzzy_system import FuzzySystem, Rule, system_json
from rehab_dashboard.dashboard.panel.bindings import Bindings, Control
from rehab_dashboard.dashboard.panel.notices import Guard
from rehab_dashboard.dashboard.panel.rules_system import rule_grid, rule_text
from rehab_dashboard.reporting.figures.system import loaded_system

__all__ = ["NO_RULE", "SystemRules", "edited"]

NO_RULE = "—"
"""The *Then* button that removes the selected cell's rule."""
_EMPTY = "·"
_CONNECTIONS = ("AND", "OR")


def _unique(label: str, n: int) -> str:
    return label + "\u200b" * n  # a button group needs distinct options


def _index(option: str) -> int:
    return len(option) - len(option.rstrip("\u200b"))


def _shape(system: FuzzySystem) -> list[int]:
    return [len(v.terms) for v in (*system.inputs, system.output)]


def _names(system: FuzzySystem) -> list[list[str]]:
    return [[t.name for t in v.terms] for v in (*system.inputs, system.output)]


def edited(
    system: FuzzySystem,
    cell: tuple[int, int],
    *,
    consequent: int | None = None,
    weight: float | None = None,
    connection: int | None = None,
) -> FuzzySystem:
    """``system`` with the rule of ``cell`` (0-based terms of input 1 and input 2) changed:
    its ``consequent`` (1-based output term; 0 removes the rule), ``weight`` or ``connection``
    (1 AND, 2 OR); an empty cell given a consequent gets a new AND rule of weight 1. The result
    is checked as any system is (:class:`~rehab_dashboard.core.config.fuzzy_system.ConfigError`
    naming the part, e.g. a system left without rules).

    Args:
        system: the fuzzy system.
        cell: the cell edited.
        consequent: its new consequent, or None to keep it.
        weight: its rule's new weight in [0, 1], or None.
        connection: its rule's new connection, or None.
    """
    cells, _ = rule_grid(system)
    rules = list(system.rules)
    n = cells.get(cell)
    if n is None:
        if not consequent:
            return system
        rules.append(Rule((cell[0] + 1, cell[1] + 1), consequent))
    elif consequent == 0:
        del rules[n]
    else:
        changes: dict[str, Any] = {"consequent": consequent, "weight": weight}
        changes["connection"] = connection
        rules[n] = dataclasses.replace(
            rules[n], **{k: v for k, v in changes.items() if v is not None}
        )
    return dataclasses.replace(system, rules=tuple(rules))


class SystemRules:
    """The buttons that edit a general system's rule table (hidden without one).

    Args:
        gui: Where the widgets go (the Fuzzy rules tab, at the place of the call).
        bindings: The sidebar's controls (the edits go through them).
        guard: Runs the buttons' callbacks.
        selected_changed: Called with the selected cell after a click selects one (the table
            outlines it).
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        bindings: Bindings,
        *,
        guard: Guard,
        selected_changed: Callable[[tuple[int, int]], None],
    ) -> None:
        self._gui = gui
        self._bindings = bindings
        self._guard = guard
        self._selected_changed = selected_changed
        self._lock = threading.RLock()
        self._showing = False
        self.system: FuzzySystem | None = None
        """The system the buttons show."""
        self.selected = (0, 0)
        """(row, column) of the cell being edited."""
        self._pending: FuzzySystem | None = None
        self.folder = gui.add_folder("Edit rules", visible=False)
        with self.folder:
            self._grid = gui.add_folder("Cells", expand_by_default=True)
            self.rows: list[Any] = []
            """One button group per term of input 1; its buttons are the cells."""
            self.setter: Any = gui.add_button_group("Then", options=(NO_RULE,))
            self.setter.on_click(guard.on_event(self._set_clicked))
            self.weight: Any = gui.add_number(
                "Weight", 1.0, min=0.0, max=1.0, step=0.05, hint="the selected rule's weight [0, 1]"
            )
            self.weight.on_update(guard.on_event(self._weight_changed))
            self.connection: Any = gui.add_dropdown(
                "AND / OR", _CONNECTIONS, hint="how the selected rule joins its two inputs"
            )
            self.connection.on_update(guard.on_event(self._connection_changed))
            self.editing = gui.add_markdown("")
        self.control: Control = bindings.add([], self._read, self._write)

    # -- showing --------------------------------------------------------------------------
    def show(self, system: FuzzySystem | None) -> None:
        """Show ``system``'s rules in the buttons (None: hide them)."""
        with self._lock:
            if system == self.system:
                return
            old, self.system = self.system, system
            self.folder.visible = system is not None
            if system is None:
                return
            if old is None or _names(system) != _names(old):  # terms added, removed, renamed
                self._build(system)
                if old is None or _shape(system) != _shape(old):
                    self.selected = (0, 0)
            self._refresh()

    def _build(self, system: FuzzySystem) -> None:
        for group in self.rows:
            group.remove()
        self.rows = []
        with self._grid:
            for i, term in enumerate(system.inputs[0].terms):
                group = self._gui.add_button_group(
                    term.name,
                    options=self._row_options(system, i),
                    hint=f"{system.inputs[1].name}: "
                    + " ".join(t.name for t in system.inputs[1].terms),
                )
                group.on_click(self._guard.on_event(self._row_clicked(i)))
                self.rows.append(group)
        names = [t.name for t in system.output.terms] + [NO_RULE]
        self.setter.options = tuple(_unique(name, k) for k, name in enumerate(names))

    def _row_clicked(self, i: int) -> Callable[[], None]:
        return lambda: self.select(i, _index(str(self.rows[i].value)))

    @staticmethod
    def _row_options(system: FuzzySystem, i: int) -> tuple[str, ...]:
        cells, _ = rule_grid(system)
        out = []
        for j in range(len(system.inputs[1].terms)):
            n = cells.get((i, j))
            c = system.rules[n].consequent if n is not None else 0
            name = system.output.terms[abs(c) - 1].name if c else _EMPTY
            out.append(_unique(("NOT " if c < 0 else "") + name, j))
        return tuple(out)

    def _refresh(self) -> None:
        system = self.system
        if system is None:
            return
        for i, group in enumerate(self.rows):
            options = self._row_options(system, i)
            if tuple(group.options) != options:
                group.options = options
        cells, _ = rule_grid(system)
        n = cells.get(self.selected)
        rule = system.rules[n] if n is not None else None
        self._showing = True
        try:
            self.weight.value = rule.weight if rule else 1.0
            self.connection.value = _CONNECTIONS[(rule.connection if rule else 1) - 1]
        finally:
            self._showing = False
        self.weight.disabled = self.connection.disabled = rule is None
        i, j = self.selected
        cell = f"{system.inputs[0].terms[i].name} · {system.inputs[1].terms[j].name}"
        self.editing.content = f"Editing **{cell}**: " + (
            rule_text(system, n) if n is not None else "no rule (a consequent adds one)"
        )

    def select(self, i: int, j: int) -> None:
        """Select cell (row ``i``, column ``j``) for *Then*, *Weight* and *AND / OR*."""
        with self._lock:
            self.selected = (i, j)
            self._refresh()
        self._selected_changed((i, j))

    # -- editing --------------------------------------------------------------------------
    def _set_clicked(self) -> None:
        system = self.system
        if system is None:
            return
        k = _index(str(self.setter.value))
        self._submit(consequent=k + 1 if k < len(system.output.terms) else 0)

    def set_cell(self, i: int, j: int, consequent: str) -> None:
        """What the two clicks do: select cell (``i``, ``j``) and set its ``consequent`` (an
        output term's name, or :data:`NO_RULE`)."""
        system = self.system
        assert system is not None, "no general system is shown"
        names = [t.name for t in system.output.terms] + [NO_RULE]
        option, then = self._row_options(system, i)[j], _unique(consequent, names.index(consequent))
        for handle, value, action in (
            (self.rows[i], option, lambda: self.select(i, j)),
            (self.setter, then, self._set_clicked),
        ):
            if handle.value == value:  # a click on the same button again: no update comes
                action()
            else:
                handle.value = value

    def _weight_changed(self) -> None:
        if not self._showing:
            self._submit(weight=float(self.weight.value))

    def _connection_changed(self) -> None:
        if not self._showing:
            self._submit(connection=_CONNECTIONS.index(str(self.connection.value)) + 1)

    def _submit(self, **change: Any) -> None:
        with self._lock:
            if self.system is None:
                return
            new = edited(self.system, self.selected, **change)
            if new == self.system:
                return
            self._pending = new
        try:
            self._bindings.submit(self.control)
        finally:
            self._pending = None

    def _read(self) -> dict[str, Any]:
        system = self._pending or self.system
        return {"fuzzy.system": system_json(system) if system is not None else ""}

    def _write(self, config: Config) -> None:
        self.show(loaded_system(config.fuzzy))
