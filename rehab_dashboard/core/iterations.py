"""The iterations of one controller in one compiled call (design sections 7, 8 and 10).

A session's controller runs its N iterations one after the other: each one :func:`run_trial`
(:mod:`.kernel`), its pooled measures (:mod:`.metrics`), the learning memory carried to the next
and the learning stop of paper section 4 (:func:`should_stop`). Without a fuzzy adapter (the
traditional controller, or ILIC with ``fuzzy.enabled`` off) nothing between two iterations needs
the interpreter, so :func:`run_iterations` runs them all in compiled code; the session
(:mod:`.simulation`) then reads their measures. The results are those of the interpreter's loop
to the bit (``tests/test_simulation.py``).
"""

from __future__ import annotations

import numpy as np

from rehab_dashboard.core.controllers import Gains
from rehab_dashboard.core.dynamics import Robot
from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.kernel import Memory, Samples, Trial, run_trial
from rehab_dashboard.core.limb import Limb
from rehab_dashboard.core.metrics import BAND_START, pooled_sums, saturated_rows
from rehab_dashboard.core.plant import TimeTable

__all__ = ["POOLED", "measure_iteration", "run_iterations", "should_stop"]

POOLED = 12
"""Columns of :func:`run_iterations`' measures: the 10 pooled sums of
:func:`~rehab_dashboard.core.metrics.pooled_sums`, the saturated fraction and E_k."""


@njit()
def should_stop(history: np.ndarray, count: int, tol: float) -> bool:
    """The learning stop of paper section 4 after ``count`` iterations of RMS force errors
    ``history`` [N·m]: the last below ``tol`` [N·m], or grown twice in a row; never for
    ``tol`` ≤ 0.

    Paper section 4, design section 7.
    """
    if tol <= 0:
        return False
    last = history[count - 1]
    if last < tol:
        return True
    return count >= 3 and last > history[count - 2] > history[count - 3]


@njit(inline="always")
def measure_iteration(
    signals: tuple[np.ndarray, np.ndarray, np.ndarray], out: Samples, energy: float,
    row: np.ndarray,
) -> float:  # fmt: skip
    """Write one iteration's measures to ``row`` ``(POOLED,)`` (:data:`POOLED`): the pooled sums
    of its samples ``out`` at the period's ``signals`` (t [s], q_d [rad], q̇_d [rad/s]), the
    saturated fraction and ``energy`` = E_k; return its RMS force error [N·m], which the
    learning stop reads.

    Design sections 7 and 10.
    """
    t, qd, qd_dot = signals
    pooled = pooled_sums(t, out.q, out.qdot, qd, qd_dot, out.F, out.Fkd, out.tau, BAND_START)
    for j in range(10):
        row[j] = pooled[j]
    row[10] = saturated_rows(out.saturated)
    row[11] = energy
    return pooled[0]


@njit(nogil=True)
def run_iterations(
    trial: Trial,
    robot: Robot,
    limb: Limb,
    rom: np.ndarray,
    effort: np.ndarray,
    spasm: np.ndarray,
    gains: Gains,
    table: TimeTable,
    x0: np.ndarray,
    draws: np.ndarray,
    noise: np.ndarray,
    stack: Samples,
    learns: bool,
    stop_tol: float,
    signals: tuple[np.ndarray, np.ndarray, np.ndarray],
    measures: np.ndarray,
    frozen: np.ndarray,
    memory: Memory,
    history: np.ndarray,
    learning: np.ndarray,
    first: int,
) -> tuple[int, int]:
    """Run the iterations k = first + 1 … first + B of one controller, B = the rows of
    ``draws`` (eq. 4–6, design sections 7, 8, 10).

    Iteration k runs :func:`run_trial` with the limb of iteration k and that iteration's draws,
    and writes its samples, its measures and whether its learning was frozen to row
    k − first − 1 of ``stack``, ``measures`` and ``frozen``. ILIC's memory carries over from
    one iteration to the next, and from one call to the next through ``memory``, ``history``
    and ``learning``: a session's iterations run in one call or in blocks of consecutive ones,
    to the same bits. Returns (iterations of the block completed, samples of the diverged
    iteration that stopped them, or 0).

    Args:
        trial: the settings of an iteration (its ``learn`` is set per iteration here).
        robot: the robot.
        limb: the limb; its ``rom``, ``effort`` and ``spasm`` are replaced per iteration.
        rom: the fraction of the range of motion reached at each iteration, ``(B,)`` [1].
        effort: the voluntary effort at each iteration, ``(B,)`` [1].
        spasm: whether each iteration has a spasm, ``(B,)``.
        gains: the controller's gains.
        table: :func:`~rehab_dashboard.core.kernel.time_table`'s inputs of the period.
        x0: the start state S(0) = [q1, q̇1, q2, q̇2] of every iteration [rad, rad/s].
        draws: the disturbance draws d_m,n, ``(B, n)``.
        noise: the encoder noise, ``(B, n, 2)`` [rad], or ``(B, 0, 2)`` for none.
        stack: the samples of every iteration, each field ``(B, n, 2)`` or ``(B, n)``.
        learns: whether the controller learns (ILIC): its memory carries over and the learning
            stop applies.
        stop_tol: the learning stop's tolerance (:func:`should_stop`) [N·m].
        signals: the times t [s], q_d [rad] and q̇_d [rad/s] of the period's samples.
        measures: filled with each iteration's measures, ``(B, POOLED)`` (:data:`POOLED`).
        frozen: filled with whether each iteration's learning was frozen, ``(B,)``.
        memory: ILIC's memory before iteration first + 1 (zeros before the first), overwritten
            with the memory after the block.
        history: the RMS force errors [N·m] of the session's iterations, ``(N,)``: those before
            the block read, the block's written.
        learning: whether iteration first + 1 learns, ``(1,)``, overwritten with whether the
            next block's first does.
        first: the iterations of the session before the block.
    """
    n = draws.shape[1]
    start = memory
    learn = learning[0]
    for k in range(draws.shape[0]):
        here = Limb(limb.stiffness, limb.damping, rom[k], effort[k], spasm[k], limb.spasm_start,
                    limb.spasm_duration, limb.spasm_gain, limb.qc1, limb.qc2)  # fmt: skip
        now = Trial(trial.controller, trial.amplitude, trial.nominal, trial.dt, trial.integrator,
                    trial.substeps, trial.filter_tau, trial.filter_slope, trial.torque_max,
                    trial.disturbance, learn)  # fmt: skip
        out = Samples(stack.q[k], stack.qdot[k], stack.F[k], stack.Fkd[k], stack.tau[k],
                      stack.w[k], stack.wdot[k], stack.sigma[k], stack.saturated[k])  # fmt: skip
        next_memory = Memory(np.empty(n), np.empty((n, 2)))
        end = run_trial(now, robot, here, gains, table, x0, draws[k], noise[k], memory, out,
                        next_memory)  # fmt: skip
        if end.diverged:
            return k, end.samples
        force_rms = measure_iteration(signals, out, end.energy, measures[k])
        frozen[k] = not learn
        if learns:
            if learn:
                memory = next_memory
            history[first + k] = force_rms
            learn = learn and not should_stop(history, first + k + 1, stop_tol)
    start.sigma[:] = memory.sigma
    start.ff[:] = memory.ff
    learning[0] = learn
    return draws.shape[0], 0
