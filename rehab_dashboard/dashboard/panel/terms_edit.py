"""The membership functions of a general system, edited under their curves (design section 9).

*Variable* and *Term* choose a term; *Range lo* and *Range hi* change the variable's range (the
terms' parameters kept, as MATLAB keeps them: :mod:`~rehab_dashboard.core.config.fuzzy_range`;
the line under the fields names the terms whose place then lies outside it); *Name*, *Shape*
and its parameters (one field each, named as
:data:`~rehab_dashboard.core.config.fuzzy_edit.PARAM_NAMES` names them, each with its allowed
range, :func:`~rehab_dashboard.core.config.fuzzy_edit.param_range`) change it; *Add term* and
*Remove term* change how many terms the variable has (the rules naming a removed term go with it,
as the line under the buttons says). Every change is a new ``fuzzy.system`` given to the
sidebar's edit, as a rule edit is (:mod:`.rules_edit`): a value typed (a range's end, a
parameter) is tried as it is typed and read for good when typing pauses, like any number field;
a value out of its range is refused in one line naming the field, the value and the range, and
the fields go back to the system that runs.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import viser

from rehab_dashboard.core.config import Config, ConfigError, parse_value
from rehab_dashboard.core.config.fuzzy_edit import (
    EDIT_TERMS,
    PARAM_NAMES,
    added_term,
    check_param,
    kinds_of,
    param_range,
    range_text,
    removed_term,
    reshaped,
    rules_naming,
    variable_of,
    with_term,
)
from rehab_dashboard.core.config.fuzzy_range import (
    RANGE_ENDS,
    beyond_range,
    end_range,
    with_range,
)
from rehab_dashboard.core.config.fuzzy_system import (
    BOUND,
    MIN_WIDTH,
    FuzzySystem,
    Term,
    system_json,
)
from rehab_dashboard.dashboard.panel.bindings import Bindings, Control, format_value
from rehab_dashboard.dashboard.panel.notices import Guard
from rehab_dashboard.reporting.figures.system import loaded_system

__all__ = ["FIELDS", "TermsEditor", "variable_label"]

FIELDS = 4
"""Parameter fields (the most any kind takes)."""
_ROLES = ("Input 1", "Input 2", "Output")


def variable_label(system: FuzzySystem, v: int) -> str:
    """How *Variable* names variable ``v``: ``Input 1: Cost``.

    Args:
        system: the fuzzy system.
        v: the variable's index (0, 1: the inputs; 2: the output).
    """
    return f"{_ROLES[v]}: {variable_of(system, v).name}"


def _term_option(k: int, name: str) -> str:
    return f"{k + 1}. {name}"


class TermsEditor:
    """The widgets that edit a general system's terms (hidden without one).

    Args:
        gui: Where the widgets go (the Fuzzy rules tab, at the place of the call).
        bindings: The sidebar's controls (the edits go through them).
        guard: Runs the widgets' callbacks.
        followed: Called with the system after the config it runs is shown in the widgets (the
            rule table follows it).
        selected: Called after the widgets show a term (:attr:`selected`; its curve is drawn
            wide).
    """

    def __init__(
        self,
        gui: viser.GuiApi,
        bindings: Bindings,
        *,
        guard: Guard,
        followed: Callable[[FuzzySystem | None], None],
        selected: Callable[[], None] = lambda: None,
    ) -> None:
        self._bindings = bindings
        self._followed = followed
        self._selected = selected
        self._lock = threading.RLock()
        self._local = threading.local()
        self._showing = False
        self._shown: list[str] = []
        self._shown_range: list[str] = []
        self.system: FuzzySystem | None = None
        """The system the widgets show."""
        self.selected = (0, 0)
        """(variable, term) being edited: variable 0, 1 the inputs, 2 the output."""
        self.folder = gui.add_folder("Edit terms", visible=False)
        with self.folder:
            self.variable: Any = gui.add_dropdown("Variable", ("—",), hint="the variable edited")
            self.range: list[Any] = [gui.add_text(f"Range {e}", "") for e in RANGE_ENDS]
            """The variable's range [lo, hi] (the terms' parameters kept as they are)."""
            self.term: Any = gui.add_dropdown("Term", ("—",), hint="the term edited")
            self.name: Any = gui.add_text("Term name", "", hint="its name (unique in its variable)")
            self.shape: Any = gui.add_dropdown(
                "Shape", tuple(PARAM_NAMES), hint="its membership function (MATLAB's names)"
            )
            self.params: list[Any] = [gui.add_text(f"p{i + 1}", "") for i in range(FIELDS)]
            """The parameter fields, MATLAB's order (those the shape does not take hidden)."""
            self.ranges = gui.add_markdown("")
            self.add = gui.add_button("Add term", hint="a new last term (no rule names it yet)")
            self.remove = gui.add_button(
                "Remove term", hint="remove the term and the rules that name it"
            )
            self.removal = gui.add_markdown("")
            bindings.notes["fuzzy.system"] = gui.add_html("", visible=False)
        self.variable.on_update(guard.on_event(self._variable_picked))
        self.term.on_update(guard.on_event(self._term_picked))
        self.shape.on_update(guard.on_event(self._shape_picked))
        self.add.on_click(guard.on_event(self._add_clicked))
        self.remove.on_click(guard.on_event(self._remove_clicked))
        self.control: Control = bindings.add(
            [*self.range, self.name, *self.params], self._read, self._write, self._check
        )

    # -- showing --------------------------------------------------------------------------
    def show(self, system: FuzzySystem | None, *, again: bool = False) -> None:
        """Show ``system``'s terms in the widgets (None: hide them); ``again``: even when it is
        the system shown (fields put back after a refusal). While typed text waits for typing to
        pause, the fields are left as typed (a result arriving meanwhile must not rewrite them
        under the cursor); the edit once typing pauses shows them (``again``)."""
        with self._lock:
            if system == self.system and not again:
                return
            self.system = system
            self.folder.visible = system is not None
            if system is None:  # the next system shown (a file opened again) from its start
                self.selected = (0, 0)
            if system is not None and (again or not self._bindings.pending):
                self._refresh(system)

    def _refresh(self, system: FuzzySystem) -> None:
        v, t = self.selected
        v = min(v, 2)
        t = min(t, len(variable_of(system, v).terms) - 1)
        self.selected = (v, t)
        var = variable_of(system, v)
        term = var.terms[t]
        n = len(PARAM_NAMES[term.kind])
        self._showing = True
        try:
            with self._bindings.syncing():
                labels = tuple(variable_label(system, k) for k in range(3))
                self.variable.options = labels
                self.variable.value = labels[v]
                self._shown_range = [format_value(x) for x in var.range]
                for e, field in enumerate(self.range):
                    field.hint = f"{var.name} range {RANGE_ENDS[e]}: {end_range(var.range, e)}"
                    field.value = self._shown_range[e]
                options = tuple(_term_option(k, x.name) for k, x in enumerate(var.terms))
                self.term.options = options
                self.term.value = options[t]
                self.name.value = term.name
                self.shape.options = tuple(kinds_of(system, v))
                self.shape.value = term.kind
                self._shown = []
                for i, field in enumerate(self.params):
                    field.visible = i < n
                    if i < n:
                        text = format_value(term.params[i])
                        bounds = range_text(param_range(term.kind, term.params, i, var.range))
                        field.label = PARAM_NAMES[term.kind][i]
                        field.hint = f"{PARAM_NAMES[term.kind][i]} of {term.name}: {bounds}"
                        field.value = text
                        self._shown.append(text)
        finally:
            self._showing = False
        lo, hi = var.range
        each = " · ".join(
            f"{PARAM_NAMES[term.kind][i].split(':')[0]} ∈ "
            f"{range_text(param_range(term.kind, term.params, i, var.range))}"
            for i in range(n)
        )
        beyond = beyond_range(var)
        outside = (
            f" Outside the range (kept as they are; inputs are clipped to it): {', '.join(beyond)}."
            if beyond
            else ""
        )
        self.ranges.content = (
            f"{var.name} on [{lo:.6g}, {hi:.6g}] (its ends: lo < hi, at least {MIN_WIDTH:g} "
            f"apart, within ±{BOUND:.6g})."
            f"{outside} Allowed for {term.name}: {each}"
        )
        gone = len(rules_naming(system, v, t))
        fewest, most = EDIT_TERMS
        self.add.disabled = len(var.terms) >= most
        self.remove.disabled = len(var.terms) <= fewest
        self.removal.content = (
            f"{fewest} to {most} terms per variable. *Remove term* removes **{term.name}** and "
            f"the {gone} rule{'' if gone == 1 else 's'} naming it; the others keep their terms."
        )
        self._selected()

    def _variable_picked(self) -> None:
        system = self.system
        if self._showing or system is None:
            return
        labels = [variable_label(system, k) for k in range(3)]
        value = str(self.variable.value)
        if value in labels:
            self.select(labels.index(value), 0)

    def _term_picked(self) -> None:
        if self._showing or self.system is None:
            return
        head = str(self.term.value).split(".", 1)[0]
        if head.isdigit():
            self.select(self.selected[0], int(head) - 1)

    def select(self, v: int, t: int) -> None:
        """Edit term ``t`` of variable ``v`` (0, 1: the inputs; 2: the output)."""
        with self._lock:
            self.selected = (v, t)
            if self.system is not None:
                self._refresh(self.system)

    # -- editing --------------------------------------------------------------------------
    def _shape_picked(self) -> None:
        kind = str(self.shape.value)
        if self._showing or self._bindings.is_syncing or self.system is None:
            return
        v, t = self.selected
        term = variable_of(self.system, v).terms[t]
        if kind != term.kind and kind in kinds_of(self.system, v):
            span = variable_of(self.system, v).range
            self._submit(lambda s: with_term(s, v, t, reshaped(term, kind, span)))

    def _add_clicked(self) -> None:
        v = self.selected[0]

        def add(system: FuzzySystem) -> FuzzySystem:
            new = added_term(system, v)
            self.selected = (v, len(variable_of(new, v).terms) - 1)
            return new

        self._submit(add)

    def _remove_clicked(self) -> None:
        v, t = self.selected

        def remove(system: FuzzySystem) -> FuzzySystem:
            new = removed_term(system, v, t)
            self.selected = (v, max(0, t - 1))
            return new

        self._submit(remove)

    def _submit(self, change: Callable[[FuzzySystem], FuzzySystem]) -> None:
        self._local.change = change
        try:
            self._bindings.submit(self.control)
        finally:
            self._local.change = None

    def _typed(self, system: FuzzySystem) -> FuzzySystem:
        """``system`` with the selected variable's range and term as the fields hold them (the
        fields changed since they were shown each checked against its range; a new range first,
        so the parameters are checked against it)."""
        v, t = self.selected
        ends = [
            (e, str(field.value))
            for e, (field, shown) in enumerate(zip(self.range, self._shown_range, strict=False))
            if str(field.value) != shown
        ]
        for e, typed in ends[::-1] if self._moves_up(system, ends) else ends:
            field = f"{variable_of(system, v).name} range {RANGE_ENDS[e]}"
            allowed = end_range(variable_of(system, v).range, e)
            system = with_range(system, v, e, parse_value(field, typed, float, allowed=allowed))
        var = variable_of(system, v)
        term = var.terms[t]
        where = f"{var.name} · {term.name}"
        name = str(self.name.value).strip()
        if name != term.name:
            if not name or name in {x.name for x in var.terms} or "'" in name:
                raise ConfigError(
                    f"{where} name: {name!r} is not allowed; allowed: a name without ' that no "
                    f"other term of {var.name} has"
                )
        params = list(term.params)
        for i, text in enumerate(self._shown):
            typed = str(self.params[i].value)
            if typed == text:
                continue
            field = f"{where} {term.kind} {PARAM_NAMES[term.kind][i]}"
            bounds = param_range(term.kind, tuple(params), i, var.range)
            value = parse_value(field, typed, float, allowed=range_text(bounds))
            params[i] = check_param(field, bounds, value)
        return with_term(system, v, t, Term(name, term.kind, tuple(params)))

    def _moves_up(self, system: FuzzySystem, ends: list[tuple[int, str]]) -> bool:
        """Whether both ends were typed and the new lo is at or above the old hi (so hi goes
        first); a lo that does not read is said as it is."""
        if len(ends) < 2:
            return False
        try:
            lo = float(parse_value("lo", ends[0][1], float))
        except ConfigError:
            return False
        return lo >= variable_of(system, self.selected[0]).range[1]

    def _read(self) -> dict[str, Any]:
        self._local.error = None
        with self._lock:
            system = self.system
            if system is None:
                return {}
            change = getattr(self._local, "change", None)
            try:
                new = change(system) if change is not None else self._typed(system)
            except ConfigError as exc:
                self._local.error = exc
                new = system
        return {"fuzzy.system": system_json(new)}

    def _check(self) -> None:
        error, self._local.error = getattr(self._local, "error", None), None
        if error is not None:
            raise error

    def _write(self, config: Config) -> None:
        system = loaded_system(config.fuzzy)
        self.show(system, again=True)
        self._followed(system)
