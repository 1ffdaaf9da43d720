"""The measures of many sessions at once, their runs side by side (design sections 8 and 10).

:func:`batch_metrics` gives, for each of many configs, what
:func:`~rehab_dashboard.core.simulation.session_metrics` gives for one, to the bit
(``tests/test_lanes.py``). The runs of one controller whose shared settings agree
(:func:`lane_key`) go to the lane kernel (:mod:`.lanes`) up to :data:`LANE_WIDTH` at a time;
every other run, and every run that diverged there, is run as a single session runs it
(:func:`~rehab_dashboard.core.simulation.session_metrics`). The
measures of each run are then those of a single session: the same functions, on the same
samples. What a cohort runs for its patients.
"""

from __future__ import annotations

import threading
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import CONTROLLERS, ControllerSpec, controller_gains
from rehab_dashboard.core.controllers import controller_spec as _controller_spec
from rehab_dashboard.core.dynamics import robot_array
from rehab_dashboard.core.iterations import POOLED
from rehab_dashboard.core.kernel import Samples, empty_samples
from rehab_dashboard.core.lane_iterations import LaneWork, lane_work, run_lanes
from rehab_dashboard.core.lanes import WIDTH, lane_inputs
from rehab_dashboard.core.limb import limb_model, limb_state
from rehab_dashboard.core.session_parts import (
    Compiled,
    Shared,
    compiled_measures,
    session_inputs,
    smoothness_rows,
    trial_of,
)
from rehab_dashboard.core.simulation import session_metrics

__all__ = ["LANE_SAMPLES", "LANE_WIDTH", "batch_metrics", "lane_key"]

LANE_WIDTH = WIDTH
"""The most runs side by side in one call of the lane kernel (:data:`~.lanes.WIDTH`)."""


LANE_SAMPLES = 32_000
"""The most samples (iterations × samples per iteration) of a run that goes side by side: the
lanes' stack, which a thread keeps, is then at most some 70 MB (32 one-second iterations at
1 kHz); longer runs go alone."""


def lane_key(cfg: Config, spec: ControllerSpec, shared: Shared) -> tuple[Any, ...] | None:
    """What the runs of the controller ``spec`` side by side must share, for a session of
    ``cfg`` on the ``shared`` inputs; None for a run the lane kernel does not take (a fuzzy
    adapter, encoder noise, integrator sub-steps, more than :data:`LANE_SAMPLES` samples).

    Design section 8.
    """
    s = cfg.session
    if (spec.learns and cfg.fuzzy.enabled) or shared.noise.shape[1] > 0 or s.substeps != 1:
        return None
    if s.iterations * shared.t.size > LANE_SAMPLES:
        return None
    trial = trial_of(cfg, spec, 0.0, True)._replace(nominal=0.0)
    return (trial, robot_array(cfg.robot), id(shared.table), s.iterations,
            float(cfg.controller.stop_tol))  # fmt: skip


_KEPT = threading.local()
"""Each thread's lane stack and lane work, kept from one batch to the next (the rows of a batch
are written before they are read, and its measures taken before the next batch runs)."""


def _kept(iterations: int, samples: int) -> tuple[Samples, LaneWork]:
    """This thread's samples of :data:`WIDTH` lanes (each field ``(WIDTH, N, n, 2)`` or
    ``(WIDTH, N, n)``) and :func:`~.lane_iterations.lane_work`, made once per shape."""
    shape = (iterations, samples)
    kept = getattr(_KEPT, "room", None)
    if kept is None or kept[0] != shape:
        stack = Samples(*(np.empty((WIDTH, iterations, *a.shape)) for a in empty_samples(samples)))
        kept = _KEPT.room = (shape, stack, lane_work(samples, iterations))
    return kept[1], kept[2]


def _run_batch(
    cfgs: list[Config], shared: list[Shared], spec: ControllerSpec
) -> list[tuple[Compiled, Samples] | None]:
    """The runs of ``spec`` of the sessions ``cfgs`` (one lane key) side by side: each one's
    :class:`~rehab_dashboard.core.session_parts.Compiled` and samples, None for one that
    diverged."""
    first, inputs0 = cfgs[0], shared[0]
    n = first.session.iterations
    used = len(cfgs)
    pad = list(range(used)) + [0] * (WIDTH - used)  # the padding lanes repeat the first run
    states = [[limb_state(c.limb, k, n) for k in range(1, n + 1)] for c in cfgs]
    lanes = [(cfgs[j], states[j], shared[j]) for j in pad]
    inputs = lane_inputs(
        [limb_model(c.limb, st[0]) for c, st, _ in lanes],
        [controller_gains(c.controller) for c, _, _ in lanes],
        [(float(c.exercise.amplitude), float(c.exercise.amplitude)) for c, _, _ in lanes],
    )
    stack, work = _kept(n, inputs0.t.size)
    measures = np.empty((WIDTH, n, POOLED))
    frozen = np.zeros((WIDTH, n), dtype=np.bool_)
    redo = np.zeros(WIDTH, dtype=np.bool_)
    run_lanes(
        trial_of(first, spec, first.exercise.amplitude, True), robot_array(first.robot),
        inputs0.table, inputs,
        np.array([c.exercise.initial_state for c, _, _ in lanes], dtype=float),
        np.array([[st.rom for st in row] for _, row, _ in lanes], dtype=np.float64),
        np.array([[st.effort for st in row] for _, row, _ in lanes], dtype=np.float64),
        np.array([[st.spasm for st in row] for _, row, _ in lanes], dtype=np.bool_),
        np.stack([sh.draws for _, _, sh in lanes]), stack, spec.learns,
        float(first.controller.stop_tol), (inputs0.t, inputs0.qd, inputs0.qd_dot), measures,
        frozen, redo, used, work,
    )  # fmt: skip
    out: list[tuple[Compiled, Samples] | None] = []
    for j in range(used):
        if redo[j]:
            out.append(None)
            continue
        own = Samples(*(a[j] for a in stack))
        out.append((Compiled(n, 0, measures[j], frozen[j], states[j]), own))
    return out


def batch_metrics(
    cfgs: Sequence[Config], controllers: Iterable[str] = CONTROLLERS
) -> list[dict[str, list[dict[str, Any]]]]:
    """:func:`~rehab_dashboard.core.simulation.session_metrics` of each of ``cfgs``, the same to
    the bit: for each session, for each of ``controllers``, the fields of IterationMetrics of
    each completed iteration.

    Design sections 8 and 10.
    """
    cfgs = list(cfgs)
    names = list(controllers)
    shared = [session_inputs(c) for c in cfgs]
    robots = [robot_array(c.robot) for c in cfgs]
    out: list[dict[str, list[dict[str, Any]]]] = [{} for _ in cfgs]
    for name in names:
        spec = _controller_spec(name)
        groups: dict[tuple[Any, ...], list[int]] = {}
        for i, cfg in enumerate(cfgs):
            key = lane_key(cfg, spec, shared[i])
            if key is None:
                out[i][name] = session_metrics(cfg, [name])[name]
            else:
                groups.setdefault(key, []).append(i)
        for members in groups.values():
            for start in range(0, len(members), LANE_WIDTH):
                chunk = members[start : start + LANE_WIDTH]
                runs = _run_batch([cfgs[i] for i in chunk], [shared[i] for i in chunk], spec)
                for i, got in zip(chunk, runs, strict=True):
                    if got is None:  # diverged: as a single session runs it
                        out[i][name] = session_metrics(cfgs[i], [name])[name]
                        continue
                    run, stack = got
                    rows = compiled_measures(cfgs[i], run, shared[i], stack)
                    smooth = smoothness_rows(stack, run.done, shared[i], robots[i])
                    out[i][name] = [{**m, **vars(hs)} for m, hs in zip(rows, smooth, strict=True)]
    return [{name: o[name] for name in names} for o in out]
