"""Cohorts of virtual patients: the spec, each patient's parameters, and their metric rows.

A cohort spec (TOML) names a base config, the number of patients, a seed, the controllers, and
the config keys to vary across patients::

    scenario = "paper-variable-force"    # or: config = "base.toml" (relative to the spec)
    n = 1000                             # patients (per grid cell, when there is a grid)
    seed = 7
    controllers = ["ilic", "impedance"]  # the default

    [set]                                # fixed changes to the base, any config key
    "session.iterations" = 8

    [vary]                               # any config key
    "limb.recovery" = { dist = "uniform", low = 0.2, high = 1.0 }
    "limb.stiffness" = { dist = "normal", mean = 30, std = 8, low = 5, high = 60 }
    "controller.law" = { choice = ["sliding", "recommended"] }
    "controller.kp" = { grid = [8, 10, 12] }   # every grid value with every other: a factorial

Patient i's parameters and its disturbance seed come from ``(seed, i)`` alone, through
``numpy.random.SeedSequence(seed, spawn_key=(i,))`` (the i-th child of ``SeedSequence(seed)``):
no patient's draws depend on another's, on the order they run in, or on where they run. The
draws of one patient, in this order: ``session.seed`` (an integer in [0, 2³² − 1]), then one
draw per ``uniform``/``normal``/``choice`` key in the order of the spec. A ``normal`` key is
truncated to [low, high] by inverting its CDF on one uniform draw. Grid keys draw nothing: with
grid keys of c₁, c₂, … values there are C = c₁·c₂·… cells and ``n·C`` patients, patient i in
cell ``i mod C`` (the first grid key varying slowest).

Every row of a cohort's table is one patient × controller × iteration: the patient's index, the
controller, k, ``session.seed`` and the varied keys, every field of
:class:`~rehab_dashboard.core.simulation.IterationMetrics`, and ``diverged`` (the run diverged at or
before this iteration; its measures are then NaN). :func:`run_patients` builds no trace: it
takes each patient's :func:`~rehab_dashboard.core.simulation.session_metrics`, the runs of many
patients side by side (:func:`~rehab_dashboard.core.session_batch.batch_metrics`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import operator
from collections.abc import Sequence
from typing import Any

from rehab_dashboard.core.session_batch import batch_metrics
from rehab_dashboard.core.simulation import IterationMetrics
from rehab_dashboard.library.cohort_spec import (
    MAX_PATIENTS,
    CohortSpec,
    Vary,
    load_spec,
    parse_spec,
    patient_config,
    patient_rng,
    patient_values,
)

__all__ = [
    "MAX_PATIENTS",
    "CohortSpec",
    "Vary",
    "load_spec",
    "metric_columns",
    "parse_spec",
    "patient_config",
    "patient_rng",
    "patient_values",
    "run_patients",
]


def metric_columns() -> dict[str, str]:
    """``{column: dtype}`` of the measures: every field of IterationMetrics except k."""
    kinds = {"bool": "bool", "int": "int64"}
    return {
        f.name: kinds.get(str(f.type), "float64")
        for f in dataclasses.fields(IterationMetrics)
        if f.name != "k"
    }


def _cell(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return json.dumps(list(value))
    return value


def run_patients(spec: CohortSpec, patients: Sequence[int]) -> dict[str, list[Any]]:
    """The metric rows of the ``patients`` (their indices 0 … n − 1) of the cohort ``spec`` as
    columns (see the module docstring); no traces.

    Rows come in the order patient, controller (the spec's order), k.
    """
    measures = metric_columns()
    cols: dict[str, list[Any]] = {"patient": [], "controller": [], "k": []}
    for key in spec.keys:
        cols[key] = []
    for name in measures:
        cols[name] = []
    cols["diverged"] = []
    blank = {name: (False if kind == "bool" else math.nan) for name, kind in measures.items()}
    fields = operator.itemgetter(*measures)
    order = list(patients)
    cfgs = [patient_config(spec, i) for i in order]
    for i, cfg, runs in zip(order, cfgs, batch_metrics(cfgs, spec.controllers), strict=True):
        values = {key: _cell(cfg.get(key)) for key in spec.keys}
        n = cfg.session.iterations
        for name in spec.controllers:
            done = runs[name]  # k = 1, 2, … up to a divergence
            lost = n - len(done)
            cols["patient"].extend([i] * n)
            cols["controller"].extend([name] * n)
            cols["k"].extend(range(1, n + 1))
            for key in spec.keys:
                cols[key].extend([values[key]] * n)
            # the measures column by column: one transposition of the rows' values
            by_column = zip(*map(fields, done), strict=True) if done else [()] * len(measures)
            for col, got in zip(measures, by_column, strict=True):
                if None in got:
                    got = tuple(math.nan if v is None else v for v in got)
                cols[col].extend(got)
                cols[col].extend([blank[col]] * lost)
            cols["diverged"].extend([False] * len(done) + [True] * lost)
    return cols
