"""Two sessions side by side: convergence curves, the traces of one iteration, the config diff.

A side is a label and a computed :class:`~rehab_dashboard.core.simulation.SessionResult` (a
simulated
session, or a recording evaluated by :mod:`rehab_dashboard.library.importer`). Runs are paired by
name
(ILIC with ILIC, impedance with impedance); a recording's ``recorded`` run pairs with the other
side's ILIC run, the patient's side of the therapy.

Example::

    cmp = compare("last week", result_a, "today", result_b, iteration=8)
    print(format_comparison(cmp))
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from rehab_dashboard.core.config import Config, param_table
from rehab_dashboard.core.controllers import CONTROLLERS, LEARNER
from rehab_dashboard.core.simulation import METRIC_UNITS, SessionResult, Trace

__all__ = [
    "CURVE_METRICS",
    "Comparison",
    "ConfigChange",
    "RunPair",
    "compare",
    "comparison_dict",
    "format_comparison",
]

CURVE_METRICS = (
    "force_rms",
    "force_band",
    "position_rms",
    "speed_rms",
    "ttr",
    "mean_force",
    "epsilon",
    "target_amplitude",
    "energy",
)
"""The measures compared over the iterations."""


@dataclass(frozen=True)
class ConfigChange:
    """One key whose value differs between the two sides."""

    key: str
    """The config key (or ``scenario``)."""
    a: Any
    """Its value on side A."""
    b: Any
    """Its value on side B."""
    unit: str
    """Its unit (empty when it has none)."""


@dataclass(frozen=True)
class RunPair:
    """A run of side A against the matching run of side B."""

    a_run: str
    """Side A's run: ``ilic``, ``impedance`` or ``recorded``."""
    b_run: str
    """Side B's matching run."""
    k_a: np.ndarray
    """Iteration numbers of side A, ``(n_a,)``."""
    k_b: np.ndarray
    """Iteration numbers of side B, ``(n_b,)``."""
    curves: dict[str, tuple[np.ndarray, np.ndarray]]
    """``{metric: (values of A per iteration, values of B)}``."""
    trace_a: Trace | None
    """Side A's traces of the chosen iteration (None if it has no such iteration)."""
    trace_b: Trace | None
    """Side B's traces of the chosen iteration (None if it has no such iteration)."""

    @property
    def title(self) -> str:
        """``ilic`` or ``recorded vs ilic``."""
        return self.a_run if self.a_run == self.b_run else f"{self.a_run} vs {self.b_run}"


@dataclass(frozen=True)
class Comparison:
    """What the CLI prints and the dashboard and report plot."""

    a_label: str
    """The name of side A (a file, a saved session, a scenario)."""
    b_label: str
    """The name of side B."""
    a_config: Config
    """Side A's config."""
    b_config: Config
    """Side B's config."""
    iteration: int
    """The iteration whose traces are compared."""
    config_changes: tuple[ConfigChange, ...]
    """The keys whose values differ (and the scenario, when it does)."""
    pairs: tuple[RunPair, ...]
    """Each run of A with its matching run of B."""


def _pairing(a: SessionResult, b: SessionResult) -> list[tuple[str, str]]:
    def primary(r: SessionResult) -> str | None:
        for name in (LEARNER, "recorded"):
            if name in r.runs:
                return name
        return None

    pairs = []
    pa, pb = primary(a), primary(b)
    if pa and pb:
        pairs.append((pa, pb))
    pairs += [(n, n) for n in CONTROLLERS if n != LEARNER and n in a.runs and n in b.runs]
    return pairs


def _trace_of(result: SessionResult, run: str, k: int) -> Trace | None:
    for it in result.runs[run].iterations:
        if it.k == k:
            return it.trace
    return None


def compare(
    a_label: str,
    a: SessionResult,
    b_label: str,
    b: SessionResult,
    *,
    iteration: int | None = None,
) -> Comparison:
    """Compare two computed sessions, ``a`` named ``a_label`` and ``b`` named ``b_label``;
    ``iteration`` (the traces compared) defaults to the last one both have."""
    pairs_named = _pairing(a, b)
    if iteration is None:
        counts = [min(len(a.runs[x].iterations), len(b.runs[y].iterations)) for x, y in pairs_named]
        last = [
            a.runs[x].iterations[n - 1].k
            for (x, _), n in zip(pairs_named, counts, strict=True)
            if n
        ]
        iteration = last[0] if last else 1
    if isinstance(iteration, bool) or not isinstance(iteration, int) or iteration < 1:
        raise ValueError(f"--iteration: {iteration!r} must be a positive integer")
    units = {p.key: p.unit for p in param_table(a.config)}
    changes = tuple(
        ConfigChange(key, va, vb, units.get(key, ""))
        for key, (va, vb) in a.config.diff(b.config).items()
    )
    if a.config.scenario != b.config.scenario:
        changes = (ConfigChange("scenario", a.config.scenario, b.config.scenario, ""), *changes)
    pairs = []
    for x, y in pairs_named:
        ra, rb = a.runs[x], b.runs[y]
        pairs.append(
            RunPair(
                a_run=x,
                b_run=y,
                k_a=ra.metric("k"),
                k_b=rb.metric("k"),
                curves={m: (ra.metric(m), rb.metric(m)) for m in CURVE_METRICS},
                trace_a=_trace_of(a, x, iteration),
                trace_b=_trace_of(b, y, iteration),
            )
        )
    return Comparison(
        a_label=a_label,
        b_label=b_label,
        a_config=a.config,
        b_config=b.config,
        iteration=iteration,
        config_changes=changes,
        pairs=tuple(pairs),
    )


def _num(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _trace_summary(tr: Trace | None) -> dict[str, float | None] | None:
    if tr is None:
        return None
    fe = tr.Fkd - tr.F
    return {
        "force_rms": _num(float(np.sqrt(np.mean(fe * fe)))),
        "force_max": _num(float(np.max(np.abs(fe)))),
        "position_rms": _num(float(np.sqrt(np.mean((tr.qd - tr.q) ** 2)))),
    }


def comparison_dict(cmp: Comparison) -> dict[str, Any]:
    """The JSON form of ``compare --json`` of the comparison ``cmp``."""
    return {
        "a": cmp.a_label,
        "b": cmp.b_label,
        "iteration": cmp.iteration,
        "config_changes": [
            {"key": c.key, "a": c.a, "b": c.b, "unit": c.unit} for c in cmp.config_changes
        ],
        "runs": [
            {
                "a_run": p.a_run,
                "b_run": p.b_run,
                "k_a": [int(k) for k in p.k_a],
                "k_b": [int(k) for k in p.k_b],
                "curves": {
                    m: {"a": [_num(v) for v in va], "b": [_num(v) for v in vb]}
                    for m, (va, vb) in p.curves.items()
                },
                "iteration_a": _trace_summary(p.trace_a),
                "iteration_b": _trace_summary(p.trace_b),
            }
            for p in cmp.pairs
        ],
    }


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return "—" if not math.isfinite(v) else f"{v:.4g}"
    if isinstance(v, list | tuple):
        text = " ".join(str(x) for x in v)
        return text if len(text) <= 40 else text[:37] + "..."
    return "—" if v is None else str(v)


def format_comparison(cmp: Comparison) -> str:
    """A plain-text report of ``cmp``: the config changes, then each run's measures per
    iteration."""
    lines = [f"A: {cmp.a_label}", f"B: {cmp.b_label}", ""]
    if cmp.config_changes:
        rows = [(c.key, _fmt(c.a), _fmt(c.b), c.unit) for c in cmp.config_changes]
        w = [max(len(r[i]) for r in [("key", "A", "B", "unit"), *rows]) for i in range(4)]
        lines.append("config differences")
        lines.append(f"  {'key':<{w[0]}}  {'A':<{w[1]}}  {'B':<{w[2]}}  unit")
        for r in rows:
            lines.append(f"  {r[0]:<{w[0]}}  {r[1]:<{w[1]}}  {r[2]:<{w[2]}}  {r[3]}".rstrip())
    else:
        lines.append("config: identical")
    shown = (
        ("force_rms", "F RMS"),
        ("force_band", "F band"),
        ("position_rms", "q RMS"),
        ("ttr", "TTR"),
        ("mean_force", "F̄"),
        ("epsilon", "ε"),
    )
    for p in cmp.pairs:
        lines += ["", f"{p.title}: per iteration, A then B"]
        lines.append("   k" + "".join(f"  {h + ' A':>9} {h + ' B':>9}" for _, h in shown))
        units = "".join(f"  {METRIC_UNITS.get(m, '1'):>9} {'':>9}" for m, _ in shown)
        lines.append(("    " + units).rstrip())
        n = max(p.k_a.size, p.k_b.size)
        for i in range(n):
            k = int(p.k_a[i]) if i < p.k_a.size else int(p.k_b[i])
            cells = []
            for m, _ in shown:
                va, vb = p.curves[m]
                a = float(va[i]) if i < va.size else math.nan
                b = float(vb[i]) if i < vb.size else math.nan
                cells.append(f"  {_fmt(a):>9} {_fmt(b):>9}")
            lines.append(f"{k:>4}" + "".join(cells))
        sa, sb = _trace_summary(p.trace_a), _trace_summary(p.trace_b)
        lines.append(
            f"  iteration {cmp.iteration}: force error RMS A {_fmt(sa and sa['force_rms'])} N·m, "
            f"B {_fmt(sb and sb['force_rms'])} N·m"
        )
    return "\n".join(lines)
