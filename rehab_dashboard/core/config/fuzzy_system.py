"""A fuzzy system as MATLAB's Fuzzy Logic Toolbox describes one: two inputs, one output.

:class:`FuzzySystem` holds a Mamdani or Sugeno (zero or first order) system the way a MATLAB
``.fis`` file does: its methods, each variable's range and terms (membership function and its
parameters, in MATLAB's parameter order) and its rules (an antecedent term per input, negative
for NOT, 0 for "don't care"; a consequent term; a weight; AND or OR). Every value is checked where
the system is built and a bad one raises :class:`ConfigError` naming the part, the value and the
allowed range (paper section 2.1 describes a Mamdani system; design section 9 gives the default).

The config carries a system other than the design's 5×5 one as the key ``fuzzy.system``: the
canonical JSON text of :func:`system_json`, read back by :func:`parse_system` (cached). The
evaluator is :mod:`rehab_dashboard.core.recovery.general`; the .fis text format is the library's.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
from dataclasses import dataclass
from typing import Any

from rehab_dashboard.core.config.text import echo
from rehab_dashboard.core.errors import ConfigError

__all__ = [
    "AGG_METHODS",
    "AND_METHODS",
    "BOUND",
    "DEFUZZ_MAMDANI",
    "DEFUZZ_SUGENO",
    "IMP_METHODS",
    "MAX_RULES",
    "MAX_TERMS",
    "MF_PARAMS",
    "MIN_WIDTH",
    "ORDERED_KINDS",
    "OR_METHODS",
    "SUGENO_OUTPUTS",
    "WIDTHS",
    "FuzzySystem",
    "Rule",
    "Term",
    "Variable",
    "parse_system",
    "range_note",
    "system_json",
]

MF_PARAMS = {
    "trimf": 3, "trapmf": 4, "gaussmf": 2, "gauss2mf": 4, "gbellmf": 3, "sigmf": 2,
    "dsigmf": 4, "psigmf": 4, "pimf": 4, "smf": 2, "zmf": 2,
}  # fmt: skip
"""The membership functions of inputs (and of a Mamdani output) and their parameter counts, in
MATLAB's order: trimf [a b c], trapmf [a b c d], gaussmf [σ c], gauss2mf [σ1 c1 σ2 c2], gbellmf
[a b c], sigmf [a c], dsigmf/psigmf [a1 c1 a2 c2], pimf [a b c d], smf/zmf [a b]."""
SUGENO_OUTPUTS = {"constant": 1, "linear": 3}
"""A Sugeno output term: ``constant`` [c] or ``linear`` [p q r] (z = p·x1 + q·x2 + r)."""
AND_METHODS = ("min", "prod")
OR_METHODS = ("max", "probor")
IMP_METHODS = ("min", "prod")
AGG_METHODS = ("max", "sum", "probor")
DEFUZZ_MAMDANI = ("centroid", "bisector", "mom", "som", "lom")
DEFUZZ_SUGENO = ("wtaver", "wtsum")
ORDERED_KINDS = ("trimf", "trapmf")
"""The membership functions whose parameters must be in order (a ≤ b ≤ c (≤ d))."""
WIDTHS = {"gaussmf": (0,), "gauss2mf": (0, 2), "gbellmf": (0,)}
"""The parameters (0-based, MATLAB's order) that are widths, which must be > 0."""
MAX_TERMS = 32
"""The most terms a variable may have."""
MAX_RULES = 1024
"""The most rules a system may have."""
_MAX_NAME = 200
BOUND = 1e12
"""No range bound or parameter is larger in magnitude than this."""
MIN_WIDTH = 1e-9
"""The narrowest range a variable may have: a sigmoid's slope may be ±1000 per range width
(:func:`~.fuzzy_edit.param_range`), which at this width is the bound a parameter may reach
(:data:`BOUND`); on a narrower range the editor's fields would have no consistent limits."""


def _fail(where: str, what: str, allowed: str) -> ConfigError:
    return ConfigError(f"fuzzy.system: {where}: {what}; allowed: {allowed}")


def _name(where: str, name: Any) -> str:
    if not isinstance(name, str) or len(name) > _MAX_NAME or any(c in name for c in "'\n\r\x00"):
        raise _fail(where, f"name {echo(name)}", f"text of ≤ {_MAX_NAME} characters without '")
    return name


def _number(where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise _fail(
            where, f"{echo(v)} is not a finite number", f"numbers in [-{BOUND:g}, {BOUND:g}]"
        )
    if abs(v) > BOUND:
        raise _fail(where, f"{echo(v)} is out of range", f"numbers in [-{BOUND:g}, {BOUND:g}]")
    return float(v)


@dataclass(frozen=True)
class Term:
    """One term: its name, membership function (or Sugeno output kind) and parameters."""

    name: str
    """The term's name as the file writes it (``NB``, ``low``, ...)."""
    kind: str
    """A key of :data:`MF_PARAMS`, or ``constant``/``linear`` for a Sugeno output."""
    params: tuple[float, ...]
    """The parameters in MATLAB's order (see :data:`MF_PARAMS`). A file may list more than the
    function takes (a ``trimf`` left with a ``trapmf``'s four): as MATLAB does, the first ones
    are used and all are written back."""

    def check(self, where: str, allowed: dict[str, int]) -> None:
        """Refuse a kind not in ``allowed`` (``{kind: number of parameters}``) or parameters it
        cannot take, in one line that begins with ``where`` (the key and the term's place)."""
        _name(where, self.name)
        if self.kind not in allowed:
            raise _fail(where, f"{echo(self.kind)}", " | ".join(allowed))
        n = allowed[self.kind]
        if not n <= len(self.params) <= 16:
            raise _fail(where, f"{self.kind} has {len(self.params)} parameters", f"{n}")
        object.__setattr__(self, "params", tuple(_number(where, v) for v in self.params))
        ps = self.params[:n]  # MATLAB reads the first n and keeps the rest
        k = self.kind
        if k in ORDERED_KINDS and any(a > b for a, b in itertools.pairwise(ps)):
            raise _fail(where, f"{k} [{' '.join(f'{v:g}' for v in ps)}]", "a ≤ b ≤ c (≤ d)")
        for i in WIDTHS.get(k, ()):
            if not ps[i] > 0:
                raise _fail(where, f"{k} width {ps[i]:g}", "> 0")


@dataclass(frozen=True)
class Variable:
    """An input or the output: name, range [lo, hi] and terms (in file order)."""

    name: str
    """The variable's name as the file writes it."""
    range: tuple[float, float]
    """Its range [lo, hi], in its own units."""
    terms: tuple[Term, ...]
    """Its terms, in file order."""

    def check(self, where: str, allowed: dict[str, int]) -> None:
        """Refuse a bad name, range or term (its kind not in ``allowed``, ``{kind: number of
        parameters}``) in one line that begins with ``where`` (the key and the variable)."""
        _name(where, self.name)
        if len(self.range) != 2:
            raise _fail(where, f"range {echo(self.range)}", "[lo hi]")
        lo, hi = (_number(f"{where} range", v) for v in self.range)
        if not hi - lo >= MIN_WIDTH:
            raise _fail(where, f"range [{lo:g} {hi:g}]", f"lo < hi, at least {MIN_WIDTH:g} apart")
        object.__setattr__(self, "range", (lo, hi))
        if not 1 <= len(self.terms) <= MAX_TERMS:
            raise _fail(where, f"{len(self.terms)} terms", f"1 to {MAX_TERMS}")
        for i, t in enumerate(self.terms, 1):
            t.check(f"{where} term {i}", allowed)


@dataclass(frozen=True)
class Rule:
    """``if input1 is term a1 (AND|OR) input2 is term a2 then output is term c`` (weight w).

    A term number is 1-based; negative means NOT that term, 0 "don't care" (an input) or no
    conclusion (the output), as MATLAB's rule list writes them.
    """

    antecedent: tuple[int, int]
    """The term numbers of input 1 and input 2 (negative: NOT; 0: don't care)."""
    consequent: int
    """The output's term number (0: no conclusion)."""
    weight: float = 1.0
    """The rule's weight, in [0, 1]."""
    connection: int = 1
    """1: AND, 2: OR."""


@dataclass(frozen=True)
class FuzzySystem:
    """A two-input, one-output Mamdani or Sugeno system as a MATLAB .fis describes it."""

    name: str
    """The system's name as the file writes it."""
    type: str
    """``mamdani`` or ``sugeno``."""
    and_method: str
    """AND: ``min`` or ``prod``."""
    or_method: str
    """OR: ``max`` or ``probor``."""
    imp_method: str
    """Implication: ``min`` or ``prod`` (Mamdani)."""
    agg_method: str
    """Aggregation: ``max``, ``sum`` or ``probor`` (Mamdani)."""
    defuzz_method: str
    """Defuzzification: ``centroid``, ``bisector``, ``mom``, ``som``, ``lom`` (Mamdani) or
    ``wtaver``, ``wtsum`` (Sugeno)."""
    inputs: tuple[Variable, Variable]
    """The two inputs (in a session: the normalised ΔTTR and ΔF̄)."""
    output: Variable
    """The output (in a session: Δε)."""
    rules: tuple[Rule, ...]
    """The rules, in file order."""

    @classmethod
    def build(
        cls, name: str, kind: str, methods: Any, inputs: Any, output: Variable,
        rules: tuple[Rule, ...],
    ) -> FuzzySystem:  # fmt: skip
        """A system from its methods in MATLAB's order (AND, OR, implication, aggregation,
        defuzzification).

        Args:
            name: the system's name.
            kind: ``mamdani`` or ``sugeno``.
            methods: the five method names.
            inputs: the two input variables.
            output: the output variable.
            rules: the rules.
        """
        if len(methods) != 5 or len(inputs) != 2:
            raise _fail("System", f"{len(methods)} methods, {len(inputs)} inputs", "5 and 2")
        a, o, i, g, d = methods
        return cls(name, kind, a, o, i, g, d, (inputs[0], inputs[1]), output, tuple(rules))

    def __post_init__(self) -> None:
        _name("Name", self.name)
        mamdani = self.type == "mamdani"
        if self.type not in ("mamdani", "sugeno"):
            raise _fail("Type", echo(self.type), "mamdani | sugeno")
        defuzz = DEFUZZ_MAMDANI if mamdani else DEFUZZ_SUGENO
        for key, value, allowed in (
            ("AndMethod", self.and_method, AND_METHODS),
            ("OrMethod", self.or_method, OR_METHODS),
            ("ImpMethod", self.imp_method, IMP_METHODS),
            ("AggMethod", self.agg_method, AGG_METHODS),
            (f"DefuzzMethod of a {self.type.capitalize()} system", self.defuzz_method, defuzz),
        ):
            if value not in allowed:
                raise _fail(key, echo(value), " | ".join(allowed))
        if len(self.inputs) != 2:
            raise _fail("inputs", f"{len(self.inputs)} inputs", "2")
        for i, var in enumerate(self.inputs, 1):
            var.check(f"Input{i}", MF_PARAMS)
        self.output.check("Output1", MF_PARAMS if mamdani else SUGENO_OUTPUTS)
        if not 1 <= len(self.rules) <= MAX_RULES:
            raise _fail("Rules", f"{len(self.rules)} rules", f"1 to {MAX_RULES}")
        for n, r in enumerate(self.rules, 1):
            self._check_rule(n, r, mamdani)

    def _check_rule(self, n: int, r: Rule, mamdani: bool) -> None:
        where = f"rule {n}"
        if len(r.antecedent) != 2:
            raise _fail(where, f"{len(r.antecedent)} antecedents", "2")
        for i, (var, a) in enumerate(zip(self.inputs, r.antecedent, strict=True), 1):
            if isinstance(a, bool) or not isinstance(a, int) or abs(a) > len(var.terms):
                raise _fail(
                    where, f"names term {echo(a)} of Input{i} ({var.name})",
                    f"±1 to ±{len(var.terms)}, or 0",
                )  # fmt: skip
        if r.antecedent == (0, 0):
            raise _fail(where, "no input term (0 0)", "a term of at least one input")
        c, nout = r.consequent, len(self.output.terms)
        lo = -nout if mamdani else 0
        if isinstance(c, bool) or not isinstance(c, int) or not lo <= c <= nout:
            raise _fail(
                where, f"names term {echo(c)} of Output1 ({self.output.name})", f"{lo} to {nout}"
            )
        w = _number(where, r.weight)
        if not 0.0 <= w <= 1.0:
            raise _fail(where, f"weight {w:g}", "[0, 1]")
        object.__setattr__(r, "weight", w)
        if r.connection not in (1, 2) or isinstance(r.connection, bool):
            raise _fail(where, f"connection {echo(r.connection)}", "1 (AND) | 2 (OR)")


def system_json(s: FuzzySystem) -> str:
    """The canonical JSON text of ``s`` (the value of ``fuzzy.system``; design section 9)."""

    def var(v: Variable) -> dict[str, Any]:
        return {
            "name": v.name,
            "range": list(v.range),
            "terms": [[t.name, t.kind, list(t.params)] for t in v.terms],
        }

    data = {
        "name": s.name,
        "type": s.type,
        "methods": [s.and_method, s.or_method, s.imp_method, s.agg_method, s.defuzz_method],
        "inputs": [var(v) for v in s.inputs],
        "output": var(s.output),
        "rules": [[*r.antecedent, r.consequent, r.weight, r.connection] for r in s.rules],
    }
    return json.dumps(data, ensure_ascii=False, separators=(",", ":"), allow_nan=False)


@functools.lru_cache(maxsize=64)
def parse_system(text: str) -> FuzzySystem:
    """The :class:`FuzzySystem` of a ``fuzzy.system`` text; :class:`ConfigError` (one line) if
    it is not one (design section 9)."""
    try:
        data = json.loads(text)
        methods = data["methods"]
        if not isinstance(methods, list) or len(methods) != 5:
            raise TypeError

        def var(d: Any) -> Variable:
            return Variable(
                d["name"],
                tuple(d["range"]),
                tuple(Term(t[0], t[1], tuple(t[2])) for t in d["terms"]),
            )

        rules = tuple(Rule((r[0], r[1]), r[2], r[3], r[4]) for r in data["rules"] if len(r) == 5)
        if len(rules) != len(data["rules"]):
            raise TypeError
        return FuzzySystem.build(
            data["name"], data["type"], methods,
            tuple(var(v) for v in data["inputs"]), var(data["output"]), rules,
        )  # fmt: skip
    except ConfigError:
        raise
    except (ValueError, TypeError, KeyError, IndexError, RecursionError):
        raise ConfigError(
            f"fuzzy.system: {echo(text, 40)} is not a fuzzy system; allowed: the JSON form of a "
            "system (as an imported .fis writes it), or empty"
        ) from None


def _rng(r: tuple[float, float]) -> str:
    return f"[{r[0]:g} {r[1]:g}]"


def range_note(s: FuzzySystem) -> str:
    """The one line a session prints for a system whose ranges are not those of the therapy
    loop (inputs x_T, x_F ∈ [-1, 1], output Δε ∈ [-0.5, 0.5]); empty when they are (design
    section 9: the inputs are clipped to the system's own ranges, Δε clamped to ±0.5).

    Args:
        s: the fuzzy system.
    """
    inputs = [v.range for v in s.inputs]
    if inputs == [(-1.0, 1.0), (-1.0, 1.0)] and s.output.range == (-0.5, 0.5):
        return ""
    return (
        f"fuzzy.system {s.name!r}: input ranges {_rng(inputs[0])} and {_rng(inputs[1])}, output "
        f"{_rng(s.output.range)}; in a session the normalised ΔTTR and ΔF̄ (in [-1, 1]) are "
        "clipped to the input ranges and its output is clamped to Δε ∈ [-0.5, 0.5]"
    )
