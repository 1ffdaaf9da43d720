"""Sessions of the exercise: N iterations of each controller from the same seed (design section 8).

A session draws the disturbance d_m for every control step of every iteration once, from
``numpy.random.default_rng(seed)`` (then the encoder noise, if any), and runs each controller on
the same draws. Every iteration starts from the same state S(0) (the paper's resetting condition
B2); the ILIC learning memory (σ̂, ς̂), indexed by the sample of the period, carries from one
iteration to the next. After each ILIC iteration the fuzzy adapter may rescale the target; the
traditional impedance controller keeps the nominal target and does not learn. The clinical
smoothness measures (:mod:`.smoothness`), which feed neither the adapter nor the learning stop,
are computed for all iterations of a controller at once after its last one.
:func:`measure_session` gives the same session's measures without its traces, its iterations in
blocks on room each thread keeps, so a long session's memory does not grow with it; a cohort runs
:func:`session_metrics`, its measures as dicts. Importing this module
makes the C library's heap keep what a session frees for the next one
(:func:`~rehab_dashboard.core.libc.keep_freed_memory`).

Example::

    from rehab_dashboard import Config, run_session
    result = run_session(scenario_config("paper-variable-force"))
    result.ilic.metric("force_rms")          # one value per iteration
    result.ilic.iterations[-1].trace.F       # (1000, 2) interaction torque of the last one
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

import numpy as np

from rehab_dashboard.core.adaptation import TargetAdapter
from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import CONTROLLERS, ControllerSpec, controller_gains
from rehab_dashboard.core.controllers import controller_spec as _controller_spec
from rehab_dashboard.core.dynamics import Robot, robot_array
from rehab_dashboard.core.iterations import should_stop as learning_stops
from rehab_dashboard.core.kernel import Samples, empty_memory, empty_samples, run_trial
from rehab_dashboard.core.libc import keep_freed_memory
from rehab_dashboard.core.limb import limb_model, limb_state
from rehab_dashboard.core.metrics import measure_trial
from rehab_dashboard.core.reference import CONSTANT, target_code
from rehab_dashboard.core.results import (
    METRIC_KEYS,
    METRIC_UNITS,
    MIXED,
    TRACE_UNITS,
    ControllerRun,
    Iteration,
    IterationMetrics,
    RunMeasures,
    SessionMeasures,
    SessionResult,
    Trace,
    metric_unit,
    trace_unit,
)
from rehab_dashboard.core.session_parts import (
    Compiled,
    Shared,
    compiled_measures,
    first_carry,
    iteration_measures,
    run_compiled,
    samples_per_iteration,
    session_inputs,
    smoothness_rows,
    trial_of,
)
from rehab_dashboard.core.threads import each

__all__ = [
    "METRIC_KEYS",
    "METRIC_UNITS",
    "MIXED",
    "TRACE_UNITS",
    "Cancelled",
    "ControllerRun",
    "Iteration",
    "IterationMetrics",
    "RunMeasures",
    "SessionMeasures",
    "SessionResult",
    "Trace",
    "integrator_steps",
    "measure_session",
    "metric_unit",
    "run_session",
    "samples_per_iteration",
    "session_metrics",
    "trace_unit",
]


keep_freed_memory()  # a session's arrays on the pages the last one freed (:mod:`.libc`)

_Run = TypeVar("_Run")  # what _each_controller returns for each controller


class Cancelled(Exception):
    """A session stopped by its ``should_stop`` before it ended (see :func:`run_session`)."""


def integrator_steps(cfg: Config, controllers: Iterable[str] = CONTROLLERS) -> int:
    """The integrator steps a session of ``cfg`` runs at most: iterations × samples per
    iteration × ``session.substeps`` × the number of ``controllers`` (what one recompute costs).

    Design section 8.
    """
    s = cfg.session
    return s.iterations * samples_per_iteration(cfg) * s.substeps * len(tuple(controllers))


def run_session(
    cfg: Config,
    controllers: Iterable[str] = CONTROLLERS,
    *,
    parallel: bool = True,
    should_stop: Callable[[], bool] | None = None,
) -> SessionResult:
    """Run the session ``cfg``: ``session.iterations`` iterations of each of ``controllers``
    (``ilic``, ``impedance``), all on the same draws.

    ``should_stop``, when given, is asked before every iteration; when it answers True the run
    ends with :class:`Cancelled` (a newer edit, a server stopping).

    The controllers are independent: with ``parallel`` (and more than one core) the second runs
    on a helper thread while the first runs on the caller's, since the compiled kernel and
    measures release the GIL; the helper ends with the session. The results are the same either
    way, to the bit. A caller that already runs many sessions at once (a cohort) passes
    ``parallel=False``.

    Design section 8.
    """
    start = time.perf_counter()
    runs = _each_controller(
        cfg, controllers, lambda spec, sh: _run_controller(cfg, spec, sh, should_stop), parallel
    )
    return SessionResult(config=cfg, runs=runs, elapsed_s=time.perf_counter() - start)


def measure_session(
    cfg: Config,
    controllers: Iterable[str] = CONTROLLERS,
    *,
    parallel: bool = True,
    should_stop: Callable[[], bool] | None = None,
) -> SessionMeasures:
    """The measures of the session ``cfg`` (each of ``controllers``) without its traces:
    :func:`run_session`'s measures, divergences and order to the bit, in memory that does not
    grow with the session.

    Each controller runs its iterations in blocks on room its thread keeps (:func:`_measured`),
    so a session of many iterations touches no fresh memory for its samples: what the command
    line's tables and JSON read. ``parallel`` and ``should_stop`` as for :func:`run_session`.

    Design section 8.
    """
    start = time.perf_counter()

    def measured(spec: ControllerSpec, shared: Shared) -> RunMeasures:
        rows, at = _measured(cfg, spec, shared, should_stop)
        return RunMeasures(spec.name, tuple(IterationMetrics(**r) for r in rows), at)

    runs = _each_controller(cfg, controllers, measured, parallel)
    return SessionMeasures(config=cfg, runs=runs, elapsed_s=time.perf_counter() - start)


def _each_controller(
    cfg: Config,
    controllers: Iterable[str],
    run: Callable[[ControllerSpec, Shared], _Run],
    parallel: bool,
) -> dict[str, _Run]:
    """``{name: run(spec, shared)}`` for each of ``controllers``, all on the ``shared`` inputs of
    the session ``cfg`` (its draws, drawn once), in order; with ``parallel`` on two threads
    (:func:`~rehab_dashboard.core.threads.each`)."""
    shared = session_inputs(cfg)
    names = list(controllers)
    done = each(lambda spec: run(spec, shared), [_controller_spec(n) for n in names], parallel)
    return dict(zip(names, done, strict=True))


def _trace(out: Samples, shared: Shared, n: int) -> Trace:
    """The first ``n`` samples of the kernel's output, each signal taken by its name."""
    recorded = {name: getattr(out, name)[:n] for name in Samples._fields}
    return Trace(t=shared.t[:n], qd=shared.qd[:n], qd_dot=shared.qd_dot[:n], **recorded)


def _stack(cfg: Config, shared: Shared) -> Samples:
    """Room for the samples of every iteration, one row each: the smoothness of all of them is
    measured at once after the loop (it feeds neither the adapter nor the learning stop)."""
    n = cfg.session.iterations
    return Samples(*(np.empty((n, *a.shape)) for a in empty_samples(shared.t.size)))


_KEPT = threading.local()
"""Each thread's stack of :func:`_measured`, kept from one session to the next."""
_BLOCK_SAMPLES = 8_000
"""The most samples (rows × samples per iteration) of a kept stack: 8 one-second iterations at
1 kHz, some 1.1 MB, which the core's cache holds while the block's measures read it."""


def _kept_stack(cfg: Config, shared: Shared) -> Samples:
    """Room for a block of iterations on this thread: as many rows as :data:`_BLOCK_SAMPLES`
    samples fill (one at least, and no more than the session's iterations). Made once per shape
    and reused by every session of the thread (no session keeps it: its rows are written before
    they are read), which spares the fresh pages of the allocation."""
    samples = shared.t.size
    shape = (min(cfg.session.iterations, max(1, _BLOCK_SAMPLES // samples)), samples)
    kept = getattr(_KEPT, "stack", None)
    if kept is None or kept[0] != shape:
        room = Samples(*(np.empty((shape[0], *a.shape)) for a in empty_samples(samples)))
        kept = _KEPT.stack = (shape, room)
    stack: Samples = kept[1]
    return stack


def _compiles(cfg: Config, spec: ControllerSpec, should_stop: object = None) -> bool:
    """Whether the controller ``spec`` runs its iterations in one compiled call: without a fuzzy
    adapter, and (the dashboard's session may be stopped between iterations) no ``should_stop``
    to ask before each."""
    adapts = spec.learns and cfg.fuzzy.enabled
    return not adapts and _COMPILED_LOOP and should_stop is None


def _run_controller(
    cfg: Config,
    spec: ControllerSpec,
    shared: Shared,
    should_stop: Callable[[], bool] | None = None,
) -> ControllerRun:
    """The run of the controller ``spec`` in a session of ``cfg``, every iteration's trace kept
    (a row each of one stack)."""
    stack = _stack(cfg, shared)
    if _compiles(cfg, spec, should_stop):
        return _run_compiled(cfg, spec, shared, stack)
    robot = robot_array(cfg.robot)
    done: list[tuple[Trace, dict[str, Any]]] = []
    for k, (trace, measures) in enumerate(_interpreted(cfg, spec, shared, stack, should_stop), 1):
        if measures is None:
            return ControllerRun(spec.name, _iterations(done, stack, shared, robot), k, trace)
        done.append((trace, measures))
    return ControllerRun(spec.name, _iterations(done, stack, shared, robot), None, None)


def _interpreted(
    cfg: Config,
    spec: ControllerSpec,
    shared: Shared,
    stack: Samples,
    should_stop: Callable[[], bool] | None,
) -> Iterator[tuple[Trace, dict[str, Any] | None]]:
    """The iterations of the controller ``spec`` through the interpreter's loop, which the fuzzy
    adapter needs: for each, its trace (row (k − 1) mod B of the B rows of ``stack``) and its
    measures less the smoothness; for a diverged one its trace and None, and the run ends.

    Design sections 7, 8 and 9.
    """
    s = cfg.session
    samples = shared.t.size
    rows = stack.q.shape[0]
    robot = robot_array(cfg.robot)
    gains = controller_gains(cfg.controller)
    kind = target_code(cfg.exercise.target)
    nominal = cfg.exercise.amplitude
    x0 = np.array(cfg.exercise.initial_state, dtype=float)
    memory = empty_memory(samples, zeros=True)
    adapter = TargetAdapter(cfg.fuzzy, nominal) if spec.learns and cfg.fuzzy.enabled else None
    learn = True
    history: list[float] = []
    for k in range(1, s.iterations + 1):
        if should_stop is not None and should_stop():
            raise Cancelled(f"stopped before iteration {k} of {spec.name}")
        state = limb_state(cfg.limb, k, s.iterations)
        amplitude = adapter.amplitude if adapter else nominal
        trial = trial_of(cfg, spec, amplitude, learn)
        out = Samples(*(a[(k - 1) % rows] for a in stack))
        next_memory = empty_memory(samples)
        end = run_trial(
            trial, robot, limb_model(cfg.limb, state), gains, shared.table, x0,
            shared.draws[k - 1], shared.noise[k - 1], memory, out, next_memory,
        )  # fmt: skip
        trace = _trace(out, shared, end.samples)
        if end.diverged:
            yield trace, None
            return
        m = measure_trial(
            trace.t, trace.q, trace.qdot, trace.qd, trace.qd_dot, trace.F, trace.Fkd, trace.tau,
            trace.saturated, constant_target=kind == CONSTANT,
        )  # fmt: skip
        step = adapter.update(m.ttr, m.mean_force) if adapter else None
        yield trace, iteration_measures(cfg, k, m, step, amplitude, end.energy, state, not learn)
        if spec.learns:
            if learn:
                memory = next_memory
            history.append(m.force_rms)
            stop = float(cfg.controller.stop_tol)
            learn = learn and not learning_stops(np.array(history), len(history), stop)


def _measured(
    cfg: Config,
    spec: ControllerSpec,
    shared: Shared,
    should_stop: Callable[[], bool] | None = None,
) -> tuple[list[dict[str, Any]], int | None]:
    """The measures of each completed iteration of the controller ``spec`` in a session of
    ``cfg`` (the fields of :class:`IterationMetrics`) and the iteration that diverged, or None.

    The iterations run in blocks of the rows of this thread's kept stack (:func:`_kept_stack`),
    each block's smoothness measured before the next block overwrites it; the compiled ones hand
    ILIC's memory and learning stop from block to block (:class:`Carry`). Each row's measures
    are its own, whatever shares its block, so they are :func:`run_session`'s to the bit.

    Design sections 8 and 10.
    """
    robot = robot_array(cfg.robot)
    stack = _kept_stack(cfg, shared)
    out: list[dict[str, Any]] = []
    if _compiles(cfg, spec, should_stop):
        carry = first_carry(cfg, shared)
        for first in range(0, cfg.session.iterations, stack.q.shape[0]):
            run = run_compiled(cfg, spec, shared, stack, first, carry)
            out += _smoothed(compiled_measures(cfg, run, shared, stack), stack, shared, robot)
            if run.done < run.frozen.size:
                return out, first + run.done + 1
        return out, None
    block: list[dict[str, Any]] = []
    for k, (_, measures) in enumerate(_interpreted(cfg, spec, shared, stack, should_stop), 1):
        if measures is None:
            return out + _smoothed(block, stack, shared, robot), k
        block.append(measures)
        if len(block) == stack.q.shape[0]:
            out += _smoothed(block, stack, shared, robot)
            block = []
    return out + _smoothed(block, stack, shared, robot), None


def _smoothed(
    measures: list[dict[str, Any]], stack: Samples, shared: Shared, robot: Robot
) -> list[dict[str, Any]]:
    """``measures`` of the first rows of ``stack``, each with its smoothness measures."""
    smooth = smoothness_rows(stack, len(measures), shared, robot)
    return [{**m, **vars(hs)} for m, hs in zip(measures, smooth, strict=True)]


_COMPILED_LOOP = True
"""Run a controller without a fuzzy adapter in one compiled call (:mod:`.iterations`); the
interpreter's loop, which the adapter needs, gives the same results (the tests compare them)."""


def _run_compiled(
    cfg: Config, spec: ControllerSpec, shared: Shared, stack: Samples
) -> ControllerRun:
    """:func:`_run_controller` without an adapter: the iterations in one compiled call
    (:func:`~rehab_dashboard.core.session_parts.run_compiled`), then each one's trace."""
    run: Compiled = run_compiled(cfg, spec, shared, stack)
    measures = compiled_measures(cfg, run, shared, stack)
    n = shared.t.size
    rows = [(_trace(Samples(*(a[k] for a in stack)), shared, n), m) for k, m in enumerate(measures)]
    robot = robot_array(cfg.robot)
    lost = None
    if run.done < cfg.session.iterations:
        lost = _trace(Samples(*(a[run.done] for a in stack)), shared, run.lost)
    at = None if lost is None else run.done + 1
    return ControllerRun(spec.name, _iterations(rows, stack, shared, robot), at, lost)


def _iterations(
    done: list[tuple[Trace, dict[str, Any]]], stack: Samples, shared: Shared, robot: Robot
) -> tuple[Iteration, ...]:
    """The completed iterations, their smoothness measured together (the first rows of
    ``stack``)."""
    smooth = smoothness_rows(stack, len(done), shared, robot)
    return tuple(
        Iteration(k=measures["k"], trace=trace, metrics=IterationMetrics(**measures, **vars(hs)))
        for (trace, measures), hs in zip(done, smooth, strict=True)
    )


def session_metrics(
    cfg: Config, controllers: Iterable[str] = CONTROLLERS
) -> dict[str, list[dict[str, Any]]]:
    """The measures of a session of ``cfg`` without its traces: for each of ``controllers``, the
    fields of :class:`IterationMetrics` of each completed iteration (k = 1, 2, … up to a
    divergence), those of :func:`run_session` to the bit; the controllers one after the other,
    each as :func:`measure_session` runs it. What a cohort runs for each patient.

    Args:
        cfg: the session's config.
        controllers: the controllers to run, by name (``ilic``, ``impedance``).

    Design sections 8 and 10.
    """
    return _each_controller(
        cfg, controllers, lambda spec, shared: _measured(cfg, spec, shared)[0], parallel=False
    )
