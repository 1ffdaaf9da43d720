"""A cohort's population measures, from its table (pandas only; the report and the tab plot them).

- :func:`run_summary`: one row per patient × controller: the varied keys, the first and last
  iteration's force error RMS, the last iteration's peak |τ|, diverged, and converged (did not
  diverge, and the last force error RMS is at most ``converged_ratio`` × the first);
- :func:`fractions`: the fraction of runs that converged and that diverged, per controller;
- :func:`ttr_by_recovery`: the median TTR at every iteration, per controller and recovery group
  (the patient's recovery level r at the first iteration, in bins of 0.25);
- :func:`sensitivity`: Spearman's rank correlation of each varied numeric key with the last force
  error RMS and the last peak |τ|, per controller (runs that diverged left out).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd

from rehab_dashboard.library.cohort import CohortSpec

__all__ = [
    "OUTCOMES",
    "RECOVERY_BINS",
    "fractions",
    "recovery_group",
    "recovery_groups",
    "run_summary",
    "sensitivity",
    "ttr_by_recovery",
]

OUTCOMES = {"force_rms_last": "force error RMS at the last k", "peak_torque_last": "peak |τ|"}
"""The outcome columns of :func:`run_summary` that the sensitivity table correlates with."""
RECOVERY_BINS = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Edges of the recovery groups of :func:`ttr_by_recovery`."""


def run_summary(table: pd.DataFrame, spec: CohortSpec) -> pd.DataFrame:
    """One row per patient × controller of the cohort ``table`` of ``spec`` (see the module
    docstring)."""
    keys = list(spec.keys)
    g = table.groupby(["patient", "controller"], sort=True)
    first = g.nth(0).set_index(["patient", "controller"])
    last_k = g["k"].transform("max")
    last = table[table["k"] == last_k].set_index(["patient", "controller"])
    out = first[keys].copy()
    out["recovery_first"] = first["recovery"]
    out["force_rms_first"] = first["force_rms"]
    out["force_rms_last"] = last["force_rms"]
    out["peak_torque_last"] = last["peak_torque"]
    out["diverged"] = g["diverged"].any()
    out["converged"] = ~out["diverged"] & (
        out["force_rms_last"] <= spec.converged_ratio * out["force_rms_first"]
    )
    return out.reset_index()


def fractions(summary: pd.DataFrame) -> pd.DataFrame:
    """Per controller: runs, converged and diverged fractions [1], from :func:`run_summary`'s
    ``summary``."""
    g = summary.groupby("controller", sort=False)
    return pd.DataFrame(
        {"runs": g.size(), "converged": g["converged"].mean(), "diverged": g["diverged"].mean()}
    )


def recovery_groups() -> tuple[str, ...]:
    """The labels of the recovery groups in the order of their levels, ``r not set`` last."""
    edges = RECOVERY_BINS
    return (*(f"r {lo:g}–{hi:g}" for lo, hi in itertools.pairwise(edges)), "r not set")


def recovery_group(r: float) -> str:
    """The label of the group of the recovery level ``r`` (``r 0.25–0.5``), or ``r not set``
    (None or NaN)."""
    if r is None or not math.isfinite(r):
        return "r not set"
    edges = RECOVERY_BINS
    for lo, hi in itertools.pairwise(edges):
        if r < hi or hi == edges[-1]:
            return f"r {lo:g}–{hi:g}"
    return f"r {edges[-2]:g}–{edges[-1]:g}"


def ttr_by_recovery(table: pd.DataFrame) -> pd.DataFrame:
    """Columns controller, group, k, median TTR, patients of the cohort ``table`` (diverged
    iterations left out)."""
    first = table[table["k"] == 1].set_index(["patient", "controller"])["recovery"]
    groups = first.map(recovery_group)
    rows = table.join(groups.rename("group"), on=["patient", "controller"])
    rows = rows[~rows["diverged"]]
    rows["group"] = pd.Categorical(rows["group"], categories=recovery_groups(), ordered=True)
    g = rows.groupby(["controller", "group", "k"], sort=True, observed=True)["ttr"]
    out = pd.DataFrame({"ttr": g.median(), "patients": g.size()}).reset_index()
    out["group"] = out["group"].astype(str)  # in the groups' order, as plain labels
    return out


def sensitivity(summary: pd.DataFrame, spec: CohortSpec) -> pd.DataFrame:
    """Spearman ρ of each varied numeric key of ``spec`` with each outcome of
    :func:`run_summary`'s ``summary``, per controller.

    Index: the varied keys; columns: ``(controller, outcome)``. NaN where the key is not numeric
    (a choice of names), does not vary, or too few runs remain.
    """
    keys = [v.key for v in spec.vary]
    cols: dict[tuple[str, str], list[float]] = {}
    for name in spec.controllers:
        runs = summary[(summary["controller"] == name) & ~summary["diverged"]]
        for outcome in OUTCOMES:
            values = []
            for key in keys:
                x = runs[key]
                y = runs[outcome]
                ok = pd.api.types.is_numeric_dtype(x) and not pd.api.types.is_bool_dtype(x)
                if not ok or len(runs) < 3 or x.nunique() < 2 or y.nunique() < 2:
                    values.append(math.nan)
                    continue
                rx, ry = x.rank().to_numpy(), y.rank().to_numpy()
                values.append(float(np.corrcoef(rx, ry)[0, 1]))
            cols[(name, outcome)] = values
    frame = pd.DataFrame(cols, index=pd.Index(keys, name="key"))
    frame.columns = pd.MultiIndex.from_tuples(list(cols), names=["controller", "outcome"])
    return frame
