"""The parts of a session (:mod:`.simulation`) that do not depend on traces (design section 8).

* :func:`session_inputs`: what both controllers of a session share: the period's times, q_d and
  q̇_d, the kernel's time table, the desired hand path's length (each computed once per setting)
  and the random draws of the session's seed.
* :func:`run_compiled`: a controller without a fuzzy adapter, its iterations in one compiled call
  (:func:`~rehab_dashboard.core.iterations.run_iterations`); :func:`compiled_measures` then reads
  each completed iteration's measures and :func:`smoothness_rows` measures their smoothness.
* :func:`iteration_measures`: the measures of one iteration (design section 10) as the fields of
  :class:`~rehab_dashboard.core.results.IterationMetrics`, less the smoothness measures: the one
  place both the compiled and the interpreter's loop name them.

A session (:func:`~rehab_dashboard.core.simulation.run_session`) adds each iteration's trace; a
cohort (:func:`~rehab_dashboard.core.simulation.session_metrics`) keeps only the measures. Both
call these functions, so their measures are the same to the bit.

Only numpy and numba; no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from rehab_dashboard.core.adaptation import AdaptationStep
from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import ControllerSpec, controller_gains
from rehab_dashboard.core.dynamics import Robot, robot_array
from rehab_dashboard.core.iterations import POOLED, run_iterations
from rehab_dashboard.core.kernel import (
    RK4,
    SEMI_IMPLICIT_EULER,
    Memory,
    Samples,
    TimeTable,
    Trial,
    empty_memory,
    time_table,
)
from rehab_dashboard.core.limb import LimbState, limb_model, limb_state
from rehab_dashboard.core.metrics import TrialMeasures, settling, trial_measures
from rehab_dashboard.core.reference import CONSTANT, PERIOD, desired_trajectory, target_code
from rehab_dashboard.core.smoothness import HandSmoothness, desired_length, hand_smoothness_rows

__all__ = [
    "Carry",
    "Compiled",
    "Shared",
    "compiled_measures",
    "first_carry",
    "iteration_measures",
    "run_compiled",
    "samples_per_iteration",
    "session_inputs",
    "smoothness_rows",
    "trial_of",
]


@dataclass(frozen=True)
class Shared:
    """What both controllers of a session share: the model arrays and the random draws."""

    t: np.ndarray
    """The times of the period's samples [s]."""
    qd: np.ndarray
    """q_d at those times [rad] (design section 3)."""
    qd_dot: np.ndarray
    """q̇_d at those times [rad/s]."""
    draws: np.ndarray
    """The disturbance draws d_m of every iteration, ``(N, n)``."""
    noise: np.ndarray
    """The encoder noise of every iteration, ``(N, n, 2)`` [rad], or ``(N, 0, 2)`` for none."""
    table: TimeTable
    """The kernel's time table (:func:`kernel.time_table`), the same for every controller."""
    wanted: float
    """The desired hand path's length over one period (:func:`smoothness.desired_length`)."""


def samples_per_iteration(cfg: Config) -> int:
    """Control samples in one period of a session of ``cfg``.

    Design sections 1 and 5: T = 1 s at 1 kHz gives 1000.
    """
    return round(PERIOD / cfg.session.dt)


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


class _Frozen:
    """A read-only array as a cache key, by identity (the arrays of :func:`_period`)."""

    def __init__(self, array: np.ndarray) -> None:
        self.array = array

    def __hash__(self) -> int:
        return id(self.array)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Frozen) and other.array is self.array


@lru_cache(maxsize=32)
def _desired_length_of(qd: _Frozen, robot: Robot) -> float:
    return desired_length(qd.array, robot)


def session_inputs(cfg: Config) -> Shared:
    """The inputs both controllers of a session of ``cfg`` share: the period's arrays (computed
    once per setting and read-only), the desired hand path's length (once per period and robot)
    and the session's draws of ``session.seed`` (the disturbance, then the encoder noise).

    Design section 8.
    """
    samples = samples_per_iteration(cfg)
    draws, noise = _draws(cfg, samples)
    s = cfg.session
    t, qd, qd_dot, table = _period(
        samples, float(s.dt), int(s.substeps), target_code(cfg.exercise.target),
        float(cfg.limb.spasm_start), float(cfg.limb.spasm_duration),
    )  # fmt: skip
    wanted = _desired_length_of(_Frozen(qd), robot_array(cfg.robot))
    return Shared(t=t, qd=qd, qd_dot=qd_dot, draws=draws, noise=noise, table=table, wanted=wanted)


def trial_of(cfg: Config, spec: ControllerSpec, amplitude: float, learn: bool) -> Trial:
    """The kernel's settings of one iteration of a session of ``cfg``, of the controller
    ``spec`` at the target ``amplitude`` [N·m], learning or not (``learn``).

    Design sections 5 and 8.
    """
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


class Compiled(NamedTuple):
    """What :func:`run_compiled` returns."""

    done: int
    """Iterations of the block completed (all of them unless one diverged)."""
    lost: int
    """Samples of the diverged iteration that stopped them (0 when none did)."""
    measures: np.ndarray
    """Each iteration's measures, ``(B, POOLED)``
    (:data:`~rehab_dashboard.core.iterations.POOLED`)."""
    frozen: np.ndarray
    """Whether each iteration's learning was frozen, ``(B,)``."""
    states: list[LimbState]
    """The limb's state at each iteration."""
    first: int = 0
    """The iterations of the session before the block."""


class Carry(NamedTuple):
    """What one block of a controller's iterations hands to the next (:func:`run_compiled`)."""

    memory: Memory
    """ILIC's learning memory σ̂, ς̂ (eq. 6) before the next block."""
    history: np.ndarray
    """The RMS force errors of the session's iterations, ``(N,)`` [N·m] (the learning stop)."""
    learning: np.ndarray
    """Whether the next block's first iteration learns, ``(1,)``."""


def first_carry(cfg: Config, shared: Shared) -> Carry:
    """The :class:`Carry` before the first iteration of a session of ``cfg`` on the ``shared``
    inputs: ILIC's memory zero (eq. 6 starts from σ̂ = 0, ς̂ = 0), learning on.

    Design section 7.
    """
    return Carry(
        empty_memory(shared.t.size, zeros=True),
        np.empty(cfg.session.iterations),
        np.ones(1, dtype=np.bool_),
    )


def run_compiled(
    cfg: Config,
    spec: ControllerSpec,
    shared: Shared,
    stack: Samples,
    first: int = 0,
    carry: Carry | None = None,
) -> Compiled:
    """The iterations of the controller ``spec`` of a session of ``cfg`` without a fuzzy
    adapter, in one compiled call on the ``shared`` inputs: those after the ``first``, as many
    as ``stack`` has rows (or as remain); iteration first + j + 1's samples are row j of
    ``stack``. A session runs in blocks by passing one ``carry`` (:func:`first_carry`) to the
    calls of its blocks in turn; without one, the call starts the session (``first`` must then
    be 0: a later block started from no memory would be another session's).

    Design sections 7, 8 and 10.
    """
    s = cfg.session
    n = s.iterations
    rows = min(stack.q.shape[0], n - first)
    if carry is None:
        if first != 0:
            raise ValueError(
                f"run_compiled: first = {first} needs the carry of the blocks before it "
                "(allowed without one: first = 0)"
            )
        carry = first_carry(cfg, shared)
    states = [limb_state(cfg.limb, k, n) for k in range(first + 1, first + rows + 1)]
    measures = np.empty((rows, POOLED))
    frozen = np.zeros(rows, dtype=np.bool_)
    block = slice(first, first + rows)
    done, lost = run_iterations(
        trial_of(cfg, spec, cfg.exercise.amplitude, True), robot_array(cfg.robot),
        limb_model(cfg.limb, states[0]),
        np.array([st.rom for st in states], dtype=np.float64),
        np.array([st.effort for st in states], dtype=np.float64),
        np.array([st.spasm for st in states], dtype=np.bool_),
        controller_gains(cfg.controller), shared.table,
        np.array(cfg.exercise.initial_state, dtype=float), shared.draws[block],
        shared.noise[block], stack, spec.learns, float(cfg.controller.stop_tol),
        (shared.t, shared.qd, shared.qd_dot), measures, frozen, *carry, first,
    )  # fmt: skip
    return Compiled(done, lost, measures, frozen, states, first)


def compiled_measures(
    cfg: Config, run: Compiled, shared: Shared, stack: Samples
) -> list[dict[str, Any]]:
    """:func:`iteration_measures` of each iteration of a session of ``cfg`` that
    :func:`run_compiled` completed (``run``, on the ``shared`` inputs, its samples in
    ``stack``); the settling time and the overshoot from the samples for a constant target.

    Design section 10.
    """
    constant = target_code(cfg.exercise.target) == CONSTANT
    amplitude = cfg.exercise.amplitude
    rows = []
    for k in range(run.done):
        over = settling(shared.t, stack.F[k], stack.Fkd[k]) if constant else (None, None)
        pooled = run.measures[k].tolist()
        m = trial_measures(pooled[:10], pooled[10], *over)
        frozen = bool(run.frozen[k])
        at = run.first + k + 1
        rows.append(
            iteration_measures(cfg, at, m, None, amplitude, pooled[11], run.states[k], frozen)
        )
    return rows


def iteration_measures(
    cfg: Config, k: int, m: TrialMeasures, step: AdaptationStep | None, amplitude: float,
    energy: float, state: LimbState, frozen: bool,
) -> dict[str, Any]:  # fmt: skip
    """The measures of iteration ``k`` (design section 10) as IterationMetrics' fields, less the
    smoothness measures.

    Args:
        cfg: the session's config.
        k: the iteration (1 …).
        m: the iteration's measures of its trace.
        step: the fuzzy adapter's step after it (None without an adapter).
        amplitude: the target amplitude it ran at [N·m].
        energy: E_k, the learning energy.
        state: the limb's state in it.
        frozen: whether its learning was frozen.
    """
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


def smoothness_rows(stack: Samples, n: int, shared: Shared, robot: Robot) -> list[HandSmoothness]:
    """The smoothness measures of the first ``n`` iterations in ``stack``, all at once
    (:func:`~rehab_dashboard.core.smoothness.hand_smoothness_rows`), of the ``robot``, at the
    times and against the desired path of the ``shared`` inputs.

    Reported beside the measures of design section 10.
    """
    return hand_smoothness_rows(
        shared.t, stack.q[:n], stack.qdot[:n], shared.qd, robot, wanted=shared.wanted
    )
