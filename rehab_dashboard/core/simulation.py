"""Sessions of the exercise: N iterations of each controller from the same seed (design section 8).

A session draws the disturbance d_m for every control step of every iteration once, from
``numpy.random.default_rng(seed)`` (then the encoder noise, if any), and runs each controller on
the same draws. Every iteration starts from the same state S(0) (the paper's resetting condition
B2); the ILIC learning memory (σ̂, ς̂), indexed by the sample of the period, carries from one
iteration to the next. After each ILIC iteration the fuzzy adapter may rescale the target; the
traditional impedance controller keeps the nominal target and does not learn. The clinical
smoothness measures (:mod:`.smoothness`), which feed neither the adapter nor the learning stop,
are computed for all iterations of a controller at once after its last one.

Example::

    from rehab_dashboard import Config, run_session
    result = run_session(scenario_config("paper-variable-force"))
    result.ilic.metric("force_rms")          # one value per iteration
    result.ilic.iterations[-1].trace.F       # (1000, 2) interaction torque of the last one
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from rehab_dashboard.core.adaptation import AdaptationStep, TargetAdapter
from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import CONTROLLERS, ControllerSpec, controller_gains
from rehab_dashboard.core.controllers import controller_spec as _controller_spec
from rehab_dashboard.core.dynamics import Robot, robot_array
from rehab_dashboard.core.iterations import POOLED, run_iterations
from rehab_dashboard.core.iterations import should_stop as learning_stops
from rehab_dashboard.core.kernel import (
    RK4,
    SEMI_IMPLICIT_EULER,
    Samples,
    TimeTable,
    Trial,
    empty_memory,
    empty_samples,
    run_trial,
    time_table,
)
from rehab_dashboard.core.limb import LimbState, limb_model, limb_state
from rehab_dashboard.core.metrics import TrialMeasures, measure_trial, settling, trial_measures
from rehab_dashboard.core.reference import CONSTANT, PERIOD, desired_trajectory, target_code
from rehab_dashboard.core.results import (
    METRIC_KEYS,
    METRIC_UNITS,
    MIXED,
    TRACE_UNITS,
    ControllerRun,
    Iteration,
    IterationMetrics,
    SessionResult,
    Trace,
    metric_unit,
    trace_unit,
)
from rehab_dashboard.core.smoothness import desired_length, hand_smoothness_rows

__all__ = [
    "METRIC_KEYS",
    "METRIC_UNITS",
    "MIXED",
    "TRACE_UNITS",
    "Cancelled",
    "ControllerRun",
    "Iteration",
    "IterationMetrics",
    "SessionResult",
    "Trace",
    "integrator_steps",
    "metric_unit",
    "run_session",
    "samples_per_iteration",
    "trace_unit",
]


@dataclass(frozen=True)
class _Shared:
    """What both controllers of a session share: the model arrays and the random draws."""

    t: np.ndarray
    qd: np.ndarray
    qd_dot: np.ndarray
    draws: np.ndarray
    noise: np.ndarray
    table: TimeTable
    """The kernel's time table (:func:`kernel.time_table`), the same for every controller."""
    wanted: float
    """The desired hand path's length over one period (:func:`smoothness.desired_length`)."""


def _draws(cfg: Config, samples: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(cfg.session.seed)
    n = cfg.session.iterations
    draws = rng.uniform(-1.0, 1.0, size=(n, samples))
    std = cfg.sensing.encoder_noise
    noise = rng.normal(0.0, std, size=(n, samples, 2)) if std > 0 else np.zeros((n, 0, 2))
    return draws, noise


@lru_cache(maxsize=32)
def _period(
    samples: int, dt: float, substeps: int, kind: int, spasm_start: float, spasm_duration: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, TimeTable]:
    """The times, q_d and q̇_d of one period and the kernel's time table: the same for every
    session with these settings (a cohort's patients share them), so computed once and kept
    read-only."""
    t = np.arange(samples) * dt
    qd, qd_dot, _ = desired_trajectory(t)
    table = time_table(samples, dt, substeps, kind, spasm_start, spasm_duration)
    for a in (t, qd, qd_dot, *table):
        a.flags.writeable = False
    return t, qd, qd_dot, table


@lru_cache(maxsize=32)
def _desired_length_of(qd: _Frozen, robot: Robot) -> float:
    return desired_length(qd.array, robot)


def _desired_length(qd: np.ndarray, robot: Robot) -> float:
    """:func:`~rehab_dashboard.core.smoothness.desired_length`, once per period and robot."""
    return _desired_length_of(_Frozen(qd), robot)


class _Frozen:
    """A read-only array as a cache key, by identity (the arrays of :func:`_period`)."""

    def __init__(self, array: np.ndarray) -> None:
        self.array = array

    def __hash__(self) -> int:
        return id(self.array)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Frozen) and other.array is self.array


def samples_per_iteration(cfg: Config) -> int:
    """Control samples in one period of a session of ``cfg``.

    Design sections 1 and 5: T = 1 s at 1 kHz gives 1000.
    """
    return round(PERIOD / cfg.session.dt)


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
    samples = samples_per_iteration(cfg)
    draws, noise = _draws(cfg, samples)
    s = cfg.session
    t, qd, qd_dot, table = _period(
        samples, float(s.dt), int(s.substeps), target_code(cfg.exercise.target),
        float(cfg.limb.spasm_start), float(cfg.limb.spasm_duration),
    )  # fmt: skip
    wanted = _desired_length(qd, robot_array(cfg.robot))
    shared = _Shared(
        t=t, qd=qd, qd_dot=qd_dot, draws=draws, noise=noise, table=table, wanted=wanted
    )
    names = list(controllers)
    specs = [_controller_spec(name) for name in names]
    if parallel and len(names) > 1 and _CORES > 1:
        done = _on_two_threads(lambda spec: _run_controller(cfg, spec, shared, should_stop), specs)
    else:
        done = [_run_controller(cfg, spec, shared, should_stop) for spec in specs]
    runs = dict(zip(names, done, strict=True))
    return SessionResult(config=cfg, runs=runs, elapsed_s=time.perf_counter() - start)


_CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _on_two_threads(run: Callable[[ControllerSpec], ControllerRun],
                    specs: list[ControllerSpec]) -> list[ControllerRun]:  # fmt: skip
    """``run`` of the first spec on this thread and of the others on a helper thread started for
    them and joined before returning (so the process keeps no thread of its own: a cohort's
    pool may still fork); an exception on the helper is raised here."""
    later: list[ControllerRun] = []
    failed: list[BaseException] = []

    def helper() -> None:
        try:
            later.extend(run(spec) for spec in specs[1:])
        except BaseException as exc:  # raised again on the caller's thread
            failed.append(exc)

    thread = threading.Thread(target=helper, name="rehab-session", daemon=True)
    thread.start()
    try:
        first = run(specs[0])
    finally:
        thread.join()
    if failed:
        raise failed[0]
    return [first, *later]


def _trace(out: Samples, shared: _Shared, n: int) -> Trace:
    """The first ``n`` samples of the kernel's output, each signal taken by its name."""
    recorded = {name: getattr(out, name)[:n] for name in Samples._fields}
    return Trace(t=shared.t[:n], qd=shared.qd[:n], qd_dot=shared.qd_dot[:n], **recorded)


def _run_controller(
    cfg: Config,
    spec: ControllerSpec,
    shared: _Shared,
    should_stop: Callable[[], bool] | None = None,
) -> ControllerRun:
    s = cfg.session
    samples = shared.t.size
    robot = robot_array(cfg.robot)
    gains = controller_gains(cfg.controller)
    kind = target_code(cfg.exercise.target)
    nominal = cfg.exercise.amplitude
    x0 = np.array(cfg.exercise.initial_state, dtype=float)
    memory = empty_memory(samples, zeros=True)
    adapter = TargetAdapter(cfg.fuzzy, nominal) if spec.learns and cfg.fuzzy.enabled else None
    # every iteration's output is one row of these, so the smoothness of all of them is measured
    # at once after the loop (it feeds neither the adapter nor the learning stop)
    stack = Samples(*(np.empty((s.iterations, *a.shape)) for a in empty_samples(samples)))
    if adapter is None and _COMPILED_LOOP and should_stop is None:
        # one compiled call for every iteration; a session that may be stopped between
        # iterations (the dashboard's) takes the loop below, which asks before each
        return _run_compiled(cfg, spec, shared, stack)
    learn = True
    history: list[float] = []
    done: list[tuple[Trace, dict[str, Any]]] = []
    for k in range(1, s.iterations + 1):
        if should_stop is not None and should_stop():
            raise Cancelled(f"stopped before iteration {k} of {spec.name}")
        state = limb_state(cfg.limb, k, s.iterations)
        amplitude = adapter.amplitude if adapter else nominal
        trial = _trial(cfg, spec, amplitude, learn)
        out = Samples(*(a[k - 1] for a in stack))
        next_memory = empty_memory(samples)
        end = run_trial(
            trial, robot, limb_model(cfg.limb, state), gains, shared.table, x0,
            shared.draws[k - 1], shared.noise[k - 1], memory, out, next_memory,
        )  # fmt: skip
        trace = _trace(out, shared, end.samples)
        if end.diverged:
            return ControllerRun(spec.name, _iterations(done, stack, shared, robot), k, trace)
        m = measure_trial(
            trace.t, trace.q, trace.qdot, trace.qd, trace.qd_dot, trace.F, trace.Fkd, trace.tau,
            trace.saturated, constant_target=kind == CONSTANT,
        )  # fmt: skip
        step = adapter.update(m.ttr, m.mean_force) if adapter else None
        done.append((trace, _measures(cfg, k, m, step, amplitude, end.energy, state, not learn)))
        if spec.learns:
            if learn:
                memory = next_memory
            history.append(m.force_rms)
            stop = float(cfg.controller.stop_tol)
            learn = learn and not learning_stops(np.array(history), len(history), stop)
    return ControllerRun(spec.name, _iterations(done, stack, shared, robot), None, None)


def _trial(cfg: Config, spec: ControllerSpec, amplitude: float, learn: bool) -> Trial:
    """The kernel's settings of one iteration."""
    s = cfg.session
    return Trial(
        controller=spec.code,
        amplitude=float(amplitude),
        nominal=float(cfg.exercise.amplitude),
        dt=float(s.dt),
        integrator=RK4 if s.integrator == "rk4" else SEMI_IMPLICIT_EULER,
        substeps=int(s.substeps),
        filter_tau=float(cfg.sensing.filter_tau),
        filter_slope=cfg.sensing.filter_start == "slope",
        torque_max=math.inf if cfg.robot.torque_max is None else float(cfg.robot.torque_max),
        disturbance=float(cfg.disturbance.amplitude),
        learn=learn,
    )


_COMPILED_LOOP = True
"""Run a controller without a fuzzy adapter in one compiled call (:mod:`.iterations`); the
interpreter's loop, which the adapter needs, gives the same results (the tests compare them)."""


def _run_compiled(
    cfg: Config, spec: ControllerSpec, shared: _Shared, stack: Samples
) -> ControllerRun:
    """:func:`_run_controller` without an adapter: the iterations in one compiled call."""
    s = cfg.session
    n = s.iterations
    states = [limb_state(cfg.limb, k, n) for k in range(1, n + 1)]
    base = limb_model(cfg.limb, states[0])
    measures = np.empty((n, POOLED))
    frozen = np.zeros(n, dtype=np.bool_)
    robot = robot_array(cfg.robot)
    done, lost = run_iterations(
        _trial(cfg, spec, cfg.exercise.amplitude, True), robot, base,
        np.array([st.rom for st in states], dtype=np.float64),
        np.array([st.effort for st in states], dtype=np.float64),
        np.array([st.spasm for st in states], dtype=np.bool_),
        controller_gains(cfg.controller), shared.table,
        np.array(cfg.exercise.initial_state, dtype=float), shared.draws, shared.noise, stack,
        spec.learns, float(cfg.controller.stop_tol), (shared.t, shared.qd, shared.qd_dot),
        measures, frozen,
    )  # fmt: skip
    constant = target_code(cfg.exercise.target) == CONSTANT
    rows: list[tuple[Trace, dict[str, Any]]] = []
    for k in range(done):
        trace = _trace(Samples(*(a[k] for a in stack)), shared, shared.t.size)
        over = settling(trace.t, trace.F, trace.Fkd) if constant else (None, None)
        m = trial_measures(measures[k, :10].tolist(), float(measures[k, 10]), *over)
        energy, state = float(measures[k, 11]), states[k]
        amplitude = cfg.exercise.amplitude
        rows.append(
            (trace, _measures(cfg, k + 1, m, None, amplitude, energy, state, bool(frozen[k])))
        )
    if done < n:
        trace = _trace(Samples(*(a[done] for a in stack)), shared, lost)
        return ControllerRun(spec.name, _iterations(rows, stack, shared, robot), done + 1, trace)
    return ControllerRun(spec.name, _iterations(rows, stack, shared, robot), None, None)


def _measures(
    cfg: Config, k: int, m: TrialMeasures, step: AdaptationStep | None, amplitude: float,
    energy: float, state: LimbState, frozen: bool,
) -> dict[str, Any]:  # fmt: skip
    """The measures of iteration k (design section 10) as IterationMetrics' fields, less the
    smoothness measures."""
    return dict(
        k=k,
        **vars(m),
        epsilon=step.epsilon if step else 0.0,
        target_amplitude=amplitude,
        energy=energy,
        recovery=state.recovery,
        spasm=state.spasm,
        x_t=step.x_t if step else 0.0,
        x_f=step.x_f if step else 0.0,
        delta_epsilon=step.delta_epsilon if step else 0.0,
        learning_frozen=frozen,
        torque_limit_exceeded=m.peak_torque > cfg.session.torque_limit,
    )


def _iterations(
    done: list[tuple[Trace, dict[str, Any]]], stack: Samples, shared: _Shared, robot: Robot
) -> tuple[Iteration, ...]:
    """The completed iterations, their smoothness measured together (the first rows of
    ``stack``)."""
    n = len(done)
    smooth = hand_smoothness_rows(
        shared.t, stack.q[:n], stack.qdot[:n], shared.qd, robot, wanted=shared.wanted
    )
    return tuple(
        Iteration(k=measures["k"], trace=trace, metrics=IterationMetrics(**measures, **vars(hs)))
        for (trace, measures), hs in zip(done, smooth, strict=True)
    )
