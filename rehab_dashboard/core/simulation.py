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
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from rehab_dashboard.core.adaptation import TargetAdapter
from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import CONTROLLERS, ControllerSpec, controller_gains
from rehab_dashboard.core.controllers import controller_spec as _controller_spec
from rehab_dashboard.core.dynamics import Robot, robot_array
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
from rehab_dashboard.core.limb import limb_model, limb_state
from rehab_dashboard.core.metrics import measure_trial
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


def samples_per_iteration(cfg: Config) -> int:
    """Control samples in one period.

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
    should_stop: Callable[[], bool] | None = None,
) -> SessionResult:
    """Run ``cfg.session.iterations`` iterations of each of ``controllers``, all on the same draws.

    ``should_stop``, when given, is asked before every iteration; when it answers True the run
    ends with :class:`Cancelled` (a newer edit, a server stopping).

    Design section 8.
    """
    start = time.perf_counter()
    samples = samples_per_iteration(cfg)
    t = np.arange(samples) * cfg.session.dt
    qd, qd_dot, _ = desired_trajectory(t)
    draws, noise = _draws(cfg, samples)
    s = cfg.session
    table = time_table(
        samples, s.dt, s.substeps, target_code(cfg.exercise.target), cfg.limb.spasm_start,
        cfg.limb.spasm_duration,
    )  # fmt: skip
    wanted = desired_length(qd, robot_array(cfg.robot))
    shared = _Shared(
        t=t, qd=qd, qd_dot=qd_dot, draws=draws, noise=noise, table=table, wanted=wanted
    )
    runs = {}
    for name in controllers:
        runs[name] = _run_controller(cfg, _controller_spec(name), shared, should_stop)
    return SessionResult(config=cfg, runs=runs, elapsed_s=time.perf_counter() - start)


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
    torque_max = math.inf if cfg.robot.torque_max is None else cfg.robot.torque_max
    # every iteration's output is one row of these, so the smoothness of all of them is measured
    # at once after the loop (it feeds neither the adapter nor the learning stop)
    stack = Samples(*(np.empty((s.iterations, *a.shape)) for a in empty_samples(samples)))
    learn = True
    history: list[float] = []
    done: list[tuple[Trace, dict[str, Any]]] = []
    for k in range(1, s.iterations + 1):
        if should_stop is not None and should_stop():
            raise Cancelled(f"stopped before iteration {k} of {spec.name}")
        state = limb_state(cfg.limb, k, s.iterations)
        amplitude = adapter.amplitude if adapter else nominal
        trial = Trial(
            controller=spec.code,
            amplitude=float(amplitude),
            nominal=float(nominal),
            dt=float(s.dt),
            integrator=RK4 if s.integrator == "rk4" else SEMI_IMPLICIT_EULER,
            substeps=int(s.substeps),
            filter_tau=float(cfg.sensing.filter_tau),
            filter_slope=cfg.sensing.filter_start == "slope",
            torque_max=float(torque_max),
            disturbance=float(cfg.disturbance.amplitude),
            learn=learn,
        )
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
        measures = dict(
            k=k,
            **vars(m),
            epsilon=step.epsilon if step else 0.0,
            target_amplitude=amplitude,
            energy=end.energy,
            recovery=state.recovery,
            spasm=state.spasm,
            x_t=step.x_t if step else 0.0,
            x_f=step.x_f if step else 0.0,
            delta_epsilon=step.delta_epsilon if step else 0.0,
            learning_frozen=not learn,
            torque_limit_exceeded=m.peak_torque > s.torque_limit,
        )
        done.append((trace, measures))
        if spec.learns:
            if learn:
                memory = next_memory
            history.append(m.force_rms)
            learn = learn and not _should_stop(history, cfg.controller.stop_tol)
    return ControllerRun(spec.name, _iterations(done, stack, shared, robot), None, None)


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


def _should_stop(history: list[float], tol: float) -> bool:
    """The learning stop of paper section 4: error below ``tol``, or grown twice in a row."""
    if tol <= 0:
        return False
    if history[-1] < tol:
        return True
    return len(history) >= 3 and history[-1] > history[-2] > history[-3]
