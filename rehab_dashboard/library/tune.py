"""Tuning a fuzzy system over a cohort with Optuna: seeded, resumable, written to a directory.

Each trial is one fuzzy system: the spec's starting system (:mod:`~.tune_spec`) with the rule
conclusions and/or Gaussian terms the sampler (Optuna's TPE, seeded by the spec) proposes. The
search cohort runs it: the patients are cut into chunks and run on the cohort's schedulers
(:func:`~rehab_dashboard.library.cohort_pools.make_pool`: ``local``, ``dask`` or a
``tcp://`` Dask scheduler; one pool for the whole search), and the objective is the spec's
weighted sum of the run measures' means over the scored controller's runs. The first trial is
the starting system itself, so the best is never worse than it on the search cohort.

``DIR`` receives ``study.journal`` (Optuna's journal of every trial, which ``resume`` continues),
``tune.json`` (the spec as parsed), and when the trials are done ``best.fis``,
``trials.parquet`` (one row per trial: its number, state, objective and parameters) and the report
(``report.html``, written by the caller's ``report``) comparing the best system with the starting
one on the validation cohort, whose patients the search never ran. A new search's sampler is
seeded with the spec's seed, so the same spec gives the same trials; a resumed one continues from
the trials in the journal with a sampler seeded by (seed, trials so far), so it does not replay
the proposals of its first start (its later trials may differ from an uninterrupted run's; the
trials already done do not).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fuzzy_system import FuzzySystem, system_json
from rehab_dashboard.core.recovery.systems import design_form
from rehab_dashboard.core.recovery.terms import LABELS
from rehab_dashboard.library.cohort import CohortSpec
from rehab_dashboard.library.cohort_dir import assemble, parquet_writer, write_atomic
from rehab_dashboard.library.cohort_pools import make_pool
from rehab_dashboard.library.cohort_progress import Progress
from rehab_dashboard.library.cohort_stats import run_summary
from rehab_dashboard.library.fis import write_fis
from rehab_dashboard.library.tune_spec import TuneSpec

__all__ = [
    "TuneInterrupted",
    "TuneResult",
    "apply_params",
    "run_tune",
    "score",
    "start_params",
    "system_values",
]


class TuneInterrupted(KeyboardInterrupt):
    """Ctrl-C during a search: the ``done`` of ``total`` finished trials are kept in the journal
    in the directory ``out``."""

    def __init__(self, done: int, total: int, out: Path) -> None:
        self.done, self.total, self.out = done, total, out
        super().__init__(f"stopped: {done} of {total} trials done and kept in {out}; continue "
                         "with --resume")  # fmt: skip


@dataclasses.dataclass(frozen=True)
class TuneResult:
    """What a search found, and how the best and the starting system did on the validation
    cohort."""

    spec: TuneSpec
    """The search's spec."""
    start: FuzzySystem
    """The system the search started from."""
    best: FuzzySystem
    """The best system found."""
    trials: pd.DataFrame
    """One row per trial: its number, objective and parameters."""
    validation: dict[str, dict[str, float]]
    """``{"start": {measure: mean, ..., "objective": v}, "best": {...}}``."""


def _choices(s: FuzzySystem) -> list[str]:
    names = [t.name for t in s.output.terms]
    return names if len(set(names)) == len(names) else [str(i) for i in range(1, len(names) + 1)]


def _rule_name(s: FuzzySystem, n: int) -> str:
    if design_form(s) is not None:
        i, j = s.rules[n].antecedent
        return f"rule {LABELS[i - 1]} {LABELS[j - 1]}"
    return f"rule {n + 1}"


def _gauss_terms(s: FuzzySystem) -> list[tuple[int, int, str]]:
    out = []
    for v, var in enumerate((*s.inputs, s.output)):
        section = ("Input1", "Input2", "Output1")[v]
        for j, t in enumerate(var.terms):
            if t.kind == "gaussmf":
                out.append((v, j, f"{section} {j + 1} {t.name}"))
    return out


def _suggest(trial: Any, spec: TuneSpec) -> dict[str, Any]:
    s = spec.system
    params: dict[str, Any] = {}
    if "rules" in spec.search:
        for n in range(len(s.rules)):
            if s.rules[n].consequent != 0:
                params[_rule_name(s, n)] = trial.suggest_categorical(_rule_name(s, n), _choices(s))
    if "terms" in spec.search:
        for v, _j, name in _gauss_terms(s):
            lo, hi = (*s.inputs, s.output)[v].range
            params[f"{name} c"] = trial.suggest_float(f"{name} c", lo, hi)
            params[f"{name} sigma"] = trial.suggest_float(
                f"{name} sigma", 0.02 * (hi - lo), hi - lo
            )
    return params


def start_params(spec: TuneSpec) -> dict[str, Any]:
    """The parameters of the starting system of ``spec`` (the first trial)."""
    s, out = spec.system, dict[str, Any]()
    choices = _choices(s)
    if "rules" in spec.search:
        for n, r in enumerate(s.rules):
            if r.consequent != 0:
                out[_rule_name(s, n)] = choices[abs(r.consequent) - 1]
    if "terms" in spec.search:
        variables = (*s.inputs, s.output)
        for v, j, name in _gauss_terms(s):
            sigma, c = variables[v].terms[j].params[:2]
            lo, hi = variables[v].range
            out[f"{name} c"] = min(max(c, lo), hi)
            out[f"{name} sigma"] = min(max(sigma, 0.02 * (hi - lo)), hi - lo)
    return out


def apply_params(s: FuzzySystem, params: dict[str, Any]) -> FuzzySystem:
    """``s`` with a trial's parameters (rule conclusions, Gaussian terms) put in.

    Args:
        s: the starting system.
        params: the trial's parameters, named as :func:`run_tune` names them.
    """
    choices = _choices(s)
    rules = list(s.rules)
    for n, r in enumerate(rules):
        name = _rule_name(s, n)
        if name in params:
            k = choices.index(params[name]) + 1
            rules[n] = dataclasses.replace(r, consequent=-k if r.consequent < 0 else k)
    variables = [list(v.terms) for v in (*s.inputs, s.output)]
    for v, j, name in _gauss_terms(s):
        if f"{name} c" in params:
            t = variables[v][j]
            new = (params[f"{name} sigma"], params[f"{name} c"], *t.params[2:])
            variables[v][j] = dataclasses.replace(t, params=new)
    vs = [dataclasses.replace(var, terms=tuple(ts)) for var, ts in
          zip((*s.inputs, s.output), variables, strict=True)]  # fmt: skip
    return FuzzySystem.build(
        s.name, s.type, (s.and_method, s.or_method, s.imp_method, s.agg_method, s.defuzz_method),
        vs[:2], vs[2], tuple(rules),
    )  # fmt: skip


def system_values(s: FuzzySystem) -> dict[str, Any]:
    """The config values that make a config run ``s`` (the design's keys for its shape).

    Args:
        s: the fuzzy system.
    """
    form = design_form(s)
    if form is None:
        return {"fuzzy.system": system_json(s)}
    out: dict[str, Any] = {f"fuzzy.{k}": v for k, v in form[1]._asdict().items()}
    return out | {"fuzzy.rules": form[0], "fuzzy.system": ""}


def score(spec: TuneSpec, cohort: CohortSpec, table: pd.DataFrame) -> dict[str, float]:
    """The means of the objective's measures over the scored controller's runs, and
    ``objective``: their weighted sum (a diverged run's measures left out; none left: inf).

    Args:
        spec: the tuning spec (objective, controller).
        cohort: the cohort the table is of.
        table: its rows.
    """
    summary = run_summary(table, cohort)
    runs = summary[summary["controller"] == spec.controller]
    out: dict[str, float] = {}
    for col, _w in spec.objective:
        values = runs[col].astype(float)
        out[col] = float(values.mean()) if values.notna().any() else math.inf
    total = sum(w * out[col] for col, w in spec.objective)
    out["objective"] = total if math.isfinite(total) else math.inf
    return out


def _run(pool: Any, cohort: CohortSpec, size: int) -> pd.DataFrame:
    ranges = [(a, min(a + size, cohort.patients)) for a in range(0, cohort.patients, size)]
    futures = {pool.submit(cohort, a, b): a for a, b in ranges}
    frames = {futures[f]: f.result() for f in pool.completed(set(futures))}
    return assemble([frames[k] for k in sorted(frames)], cohort)


def _with(cohort: CohortSpec, s: FuzzySystem) -> CohortSpec:
    return dataclasses.replace(cohort, base=cohort.base.with_overrides(system_values(s)))


def _prepare(out: Path, spec: TuneSpec, resume: bool) -> None:
    manifest = out / "tune.json"
    mine = json.dumps(spec.to_dict(), sort_keys=True)
    if resume:
        if not manifest.is_file():
            raise ConfigError(f"--resume: {out} holds no search; allowed: the directory of one")
        if manifest.read_text(encoding="utf-8") != mine:
            raise ConfigError(f"--resume: {out} holds a search of another spec; allowed: the same")
        return
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError(
            f"--out: {out} is not empty; allowed: a new or empty directory, or --resume"
        )
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(manifest, lambda fh: fh.write(mine.encode("utf-8")))


def run_tune(
    spec: TuneSpec, out: str | Path, *, trials: int | None = None, scheduler: str = "local",
    workers: int | None = None, resume: bool = False, quiet: bool = False,
    stream: IO[str] | None = None, report: Callable[[TuneResult, Path], object] | None = None,
) -> TuneResult:  # fmt: skip
    """Search ``spec`` for ``trials`` trials (default the spec's) into ``out``; see the module's
    docstring. Ctrl-C raises :class:`TuneInterrupted` after keeping the finished trials.

    Args:
        spec: the tuning spec.
        out: the directory to write.
        trials: trials in all (a resumed search runs only those not yet done).
        scheduler: ``local``, ``dask`` or ``tcp://HOST:PORT``.
        workers: workers for ``local`` and ``dask`` (default: the cores).
        resume: continue the search kept in ``out``.
        quiet: no bar; a line every 10 % instead.
        stream: where progress goes (stderr).
        report: writes ``report.html`` from the result.
    """
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    total = trials if trials is not None else spec.trials
    if not 1 <= total <= 100_000:
        raise ConfigError(f"--trials: {total} is out of range; allowed: [1, 100000]")
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    out_dir = Path(out)
    _prepare(out_dir, spec, resume)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = JournalStorage(JournalFileBackend(str(out_dir / "study.journal")))
    study = optuna.create_study(storage=storage, study_name="tune", load_if_exists=True)
    done = sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
    # seeded by (seed, trials already in the journal): a resumed search does not replay the
    # proposals its first start made
    study.sampler = optuna.samplers.TPESampler(seed=_sampler_seed(spec.seed, len(study.trials)))
    if not study.trials:
        study.enqueue_trial(start_params(spec))
    start = spec.system
    size = max(1, math.ceil(spec.cohort.patients / (4 * n_workers)))
    err = stream if stream is not None else sys.stderr
    bar = not quiet and bool(getattr(err, "isatty", lambda: False)())
    progress = Progress(total, min(done, total), bar=bar, stream=err, unit="trial", desc="tune")
    pool = make_pool(scheduler, n_workers, "processes")  # the search's and the validation's

    def objective(trial: Any) -> float:
        system = apply_params(start, _suggest(trial, spec))
        parts = score(spec, spec.cohort, _run(pool, _with(spec.cohort, system), size))
        for k, v in parts.items():
            trial.set_user_attr(k, v)
        return min(parts["objective"], 1e300)

    try:
        if done < total:
            study.optimize(
                objective, n_trials=total - done, callbacks=[lambda _s, _t: progress.update(1)]
            )
        progress.close()
        best = apply_params(start, study.best_trial.params)
        validation = {
            name: score(spec, spec.validation, _run(pool, _with(spec.validation, s), size))
            for name, s in (("start", start), ("best", best))
        }
    except KeyboardInterrupt:
        progress.close()
        with contextlib.suppress(Exception):
            pool.close(cancel=True)
        n = sum(t.state == optuna.trial.TrialState.COMPLETE for t in study.trials)
        raise TuneInterrupted(n, total, out_dir) from None
    pool.close(cancel=False)
    frame = _trials_frame(study)
    write_atomic(out_dir / "trials.parquet", parquet_writer(frame))
    write_fis(best, out_dir / "best.fis")
    result = TuneResult(spec, start, best, frame, validation)
    if report is not None:
        report(result, out_dir / "report.html")
    return result


def _sampler_seed(seed: int, started: int) -> int:
    """The sampler's seed after ``started`` trials: the spec's seed itself for a new search."""
    if started == 0:
        return seed
    return int(np.random.SeedSequence([seed, started]).generate_state(1)[0])


def _trials_frame(study: Any) -> pd.DataFrame:
    rows = []
    for t in study.trials:
        seconds = t.duration.total_seconds() if t.duration is not None else None
        row: dict[str, Any] = {"trial": t.number, "state": t.state.name, "objective": t.value}
        row["seconds"] = seconds
        row |= {f"mean {k}": v for k, v in t.user_attrs.items() if k != "objective"}
        row |= {f"param {k}": str(v) if isinstance(v, str) else v for k, v in t.params.items()}
        rows.append(row)
    return pd.DataFrame(rows)
