"""Fuzzy systems as MATLAB .fis files (Fuzzy Logic Toolbox, text format).

:func:`fis_text` writes any two-input, one-output system (paper section 2.1; design section 9) as
MATLAB's Fuzzy Logic Designer saves one; the design's 5×5 system reads::

    [System]    Type='mamdani', 2 inputs, 1 output, 25 rules, AndMethod='min', OrMethod='max',
                ImpMethod='min', AggMethod='max', DefuzzMethod='centroid'
    [Input1]    dTTR, Range=[-1 1]: five gaussmf terms NB … PB, parameters [σ c]
    [Input2]    dFmean, Range=[-1 1]: the same for the relative ΔF̄
    [Output1]   depsilon, Range=[-0.5 0.5]: the terms of Δε
    [Rules]     "i j, k (1) : 1" — if ΔTTR is term i and ΔF̄ is term j then Δε is term k,
                weight 1, AND; row-major over the rule table (rows ΔTTR, columns ΔF̄)

Numbers are written in the shortest form that reads back to the same float, so
export → import → export gives the same bytes.

:func:`fis_values` reads a file (:mod:`rehab_dashboard.library.fis_read`) into config values: a
system of the design's shape (five ``gaussmf`` terms per variable taken in file order as NB … PB,
the ranges [-1 1], [-1 1], [-0.5 0.5], min/max/min/max/centroid, 25 AND rules of weight 1, one per
cell) as ``fuzzy.rules`` and the term parameters ``fuzzy.ttr_centres`` … ``fuzzy.output_sigmas``;
any other Mamdani or Sugeno system as ``fuzzy.system``. Systems with other numbers of inputs or
outputs are refused with the reason.

Reading a file is the I/O layer's job (:mod:`rehab_dashboard.library.loaders`); ``fuzzy.fis``
records the file the values came from.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rehab_dashboard.core.config import ConfigError, FuzzyParams
from rehab_dashboard.core.config.fields import cut
from rehab_dashboard.core.config.fuzzy_system import FuzzySystem, Variable, system_json
from rehab_dashboard.core.recovery.systems import design_form, system_of
from rehab_dashboard.library.files import check_path, write_text_atomic
from rehab_dashboard.library.fis_read import Refusal, parse_fis
from rehab_dashboard.library.strict_read import read_limited

__all__ = [
    "MAX_BYTES",
    "FisError",
    "fis_system",
    "fis_text",
    "fis_values",
    "read_fis",
    "write_fis",
]

MAX_BYTES = 1024 * 1024
"""Larger .fis files are refused unread."""


class FisError(ConfigError):
    """A .fis file the evaluator cannot use; the message names the file and the reason."""


def _num(x: float) -> str:
    """The shortest text that reads back as ``x`` (integers without a decimal point)."""
    x = float(x)
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def _variable(section: str, v: Variable) -> list[str]:
    lines = ["", f"[{section}]", f"Name='{v.name}'"]
    lines += [f"Range=[{_num(v.range[0])} {_num(v.range[1])}]", f"NumMFs={len(v.terms)}"]
    for i, t in enumerate(v.terms, 1):
        lines.append(f"MF{i}='{t.name}':'{t.kind}',[{' '.join(_num(p) for p in t.params)}]")
    return lines


def fis_text(p: FuzzyParams | FuzzySystem, *, name: str | None = None) -> str:
    """The MATLAB .fis text of a system, or of the system a config's ``fuzzy`` group runs.

    Args:
        p: the system, or a ``fuzzy`` group (its ``fuzzy.system``, else its rules and terms).
        name: the system's name written (None: its own; the design's is ``rehab_recovery``).
    """
    s = p if isinstance(p, FuzzySystem) else system_of(p)
    lines = [
        "[System]",
        f"Name='{s.name if name is None else name}'",
        f"Type='{s.type}'",
        "Version=2.0",
        "NumInputs=2",
        "NumOutputs=1",
        f"NumRules={len(s.rules)}",
        f"AndMethod='{s.and_method}'",
        f"OrMethod='{s.or_method}'",
        f"ImpMethod='{s.imp_method}'",
        f"AggMethod='{s.agg_method}'",
        f"DefuzzMethod='{s.defuzz_method}'",
    ]
    lines += _variable("Input1", s.inputs[0]) + _variable("Input2", s.inputs[1])
    lines += _variable("Output1", s.output)
    lines += ["", "[Rules]"]
    for r in s.rules:
        (a1, a2), c = r.antecedent, r.consequent
        lines.append(f"{a1} {a2}, {c} ({_num(r.weight)}) : {r.connection}")
    return "\n".join(lines) + "\n"


def write_fis(p: FuzzyParams | FuzzySystem, path: str | Path) -> Path:
    """Write :func:`fis_text` to ``path`` (UTF-8); refuses an unwritable path in one line.

    Args:
        p: the system, or a config's ``fuzzy`` group.
        path: the file to write.
    """
    return write_text_atomic(path, fis_text(p), "--export-fis", FisError, encoding="utf-8")


def read_fis(path: str | Path) -> dict[str, Any]:
    """The config values of the .fis file at ``path`` (with ``fuzzy.fis`` set to it).

    Args:
        path: the .fis file.
    """
    p = check_path(path, "fuzzy.fis", FisError)
    data = read_limited(p, MAX_BYTES, "fuzzy.fis: file", FisError)
    values = fis_values(data, source=str(path))
    values["fuzzy.fis"] = str(p.resolve())
    return values


def fis_system(data: bytes | str, *, source: str = ".fis") -> FuzzySystem:
    """The system of a .fis text; :class:`FisError` naming ``source`` and the reason if unusable
    (a text over :data:`MAX_BYTES` is refused before it is read).

    Args:
        data: the file's bytes or text (UTF-8).
        source: the name the messages give the file.
    """
    if len(data) > MAX_BYTES:
        raise FisError(
            f"fuzzy.fis: {cut(source)}: {len(data) / 2**20:.1f} MB; allowed: at most "
            f"{MAX_BYTES / 2**20:g} MB"
        )
    try:
        text = data.decode("utf-8-sig") if isinstance(data, bytes) else data
    except UnicodeDecodeError as exc:
        raise FisError(
            f"fuzzy.fis: {source}: not a text file (byte {exc.start}); allowed: UTF-8 text"
        ) from None
    try:
        return parse_fis(text)
    except Refusal as exc:
        raise FisError(f"fuzzy.fis: {cut(source)}: {exc}") from None


def fis_values(data: bytes | str, *, source: str = ".fis") -> dict[str, Any]:
    """The config values of a .fis text: the design's keys for a system of its shape, else
    ``fuzzy.system`` (see the module's docstring); :class:`FisError` if unusable.

    Args:
        data: the file's bytes or text (UTF-8).
        source: the name the messages give the file.
    """
    system = fis_system(data, source=source)
    form = design_form(system)
    if form is None:
        return {"fuzzy.system": system_json(system)}
    rules, terms = form
    out: dict[str, Any] = {f"fuzzy.{key}": value for key, value in terms._asdict().items()}
    out["fuzzy.rules"] = rules
    out["fuzzy.system"] = ""
    return out
