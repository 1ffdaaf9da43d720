"""A controller's iterations for many runs side by side (design sections 7, 8 and 10).

:func:`run_lanes` is :func:`~rehab_dashboard.core.iterations.run_iterations` for
:data:`~.lanes.WIDTH` runs at once: each iteration one :func:`~.lanes.trial_lanes` of all lanes,
then each lane's measures, learning memory and learning stop, as that function takes them for
one run (the same functions: the results are the same to the bit, ``tests/test_lanes.py``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from rehab_dashboard.core.dynamics import Robot
from rehab_dashboard.core.iterations import measure_iteration, should_stop
from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.kernel import Samples, Trial
from rehab_dashboard.core.lanes import WIDTH, lane_end, start_iteration, trial_lanes
from rehab_dashboard.core.plant import TimeTable

__all__ = ["LaneWork", "lane_work", "run_lanes"]


class LaneWork(NamedTuple):
    """The arrays :func:`run_lanes` works in (:func:`lane_work`): kept from one call to the next
    by the caller, which spares the fresh pages of an allocation at every call."""

    memory: np.ndarray
    """σ̂_{k−1}, ς̂_{k−1} of every sample and lane, ``(n, 3, WIDTH)``."""
    kept: np.ndarray
    """σ̂_k, ς̂_k, ``(n, 3, WIDTH)``."""
    drawn: np.ndarray
    """One iteration's disturbance draws, ``(n, WIDTH)``."""
    history: np.ndarray
    """The RMS force errors of the learning stop, ``(WIDTH, N)``."""


def lane_work(samples: int, iterations: int) -> LaneWork:
    """Room for :func:`run_lanes` of ``samples`` samples and ``iterations`` iterations (design
    section 8)."""
    return LaneWork(np.empty((samples, 3, WIDTH)), np.empty((samples, 3, WIDTH)),
                    np.empty((samples, WIDTH)), np.empty((WIDTH, iterations)))  # fmt: skip


@njit(nogil=True)
def run_lanes(
    trial: Trial,
    robot: Robot,
    table: TimeTable,
    inputs: np.ndarray,
    x0: np.ndarray,
    rom: np.ndarray,
    effort: np.ndarray,
    spasm: np.ndarray,
    draws: np.ndarray,
    stack: Samples,
    learns: bool,
    stop_tol: float,
    signals: tuple[np.ndarray, np.ndarray, np.ndarray],
    measures: np.ndarray,
    frozen: np.ndarray,
    redo: np.ndarray,
    used: int,
    work: LaneWork,
) -> None:
    """:func:`~rehab_dashboard.core.iterations.run_iterations` of every lane, the lanes side by
    side at each sample (eq. 4–6, design sections 7, 8, 10).

    Lane j's iteration k writes its samples to ``stack``'s ``[j, k]``, its measures to
    ``measures[j, k]`` and whether its learning was frozen to ``frozen[j, k]``, as
    :func:`~rehab_dashboard.core.iterations.run_iterations` writes row k. A lane whose run
    diverges stops there with ``redo[j]`` set, and its rows are left to that function.

    Args:
        trial: the settings the lanes share (:class:`~rehab_dashboard.core.kernel.Trial`; its
            amplitudes and ``learn`` are the lanes' own).
        robot: the robot the lanes share.
        table: the period's time table.
        inputs: :func:`~.lanes.lane_inputs`' working vector of the lanes' limb, gains, A and
            F_0d amplitudes (the limb's rom, effort and spasm are set per iteration).
        x0: each lane's start state S(0), ``(lanes, 4)``.
        rom: each lane's rom at each iteration, ``(lanes, N)``; ``effort`` and ``spasm`` alike.
        effort: each lane's effort at each iteration.
        spasm: whether each lane's iteration has a spasm.
        draws: the disturbance draws, ``(lanes, N, n)``.
        stack: the samples, each field ``(lanes, N, n, 2)`` or ``(lanes, N, n)``.
        learns: whether the controller learns (ILIC).
        stop_tol: the learning stop's tolerance [N·m].
        signals: the times t [s], q_d [rad] and q̇_d [rad/s] of the period's samples.
        measures: filled, ``(lanes, N, POOLED)``.
        frozen: filled, ``(lanes, N)``.
        redo: set for the lanes whose run diverged, ``(lanes,)``.
        used: the lanes that hold runs (the first ``used``); the others pad the call to
            :data:`WIDTH` lanes and are not measured.
        work: room for the call's own arrays (:func:`lane_work`), of at least n samples and N
            iterations.
    """
    _, iterations, n = draws.shape
    x = inputs
    memory, kept, drawn, history = work
    take = np.zeros(WIDTH, dtype=np.bool_)
    memory[:n] = 0.0
    learn = np.ones(WIDTH, dtype=np.bool_)
    for lane in range(WIDTH):
        redo[lane] = False
    for k in range(iterations):
        for lane in range(WIDTH):
            start_iteration(x, lane, x0[lane], rom[lane, k], effort[lane, k], spasm[lane, k],
                            learn[lane])  # fmt: skip
            for i in range(n):
                drawn[i, lane] = draws[lane, k, i]
        trial_lanes(trial, robot, table, x, n, drawn, memory, kept, stack, k)
        for lane in range(used):
            if redo[lane]:
                continue
            energy, bad = lane_end(x, lane)
            if bad:
                redo[lane] = True
                continue
            out = Samples(stack.q[lane, k], stack.qdot[lane, k], stack.F[lane, k],
                          stack.Fkd[lane, k], stack.tau[lane, k], stack.w[lane, k],
                          stack.wdot[lane, k], stack.sigma[lane, k],
                          stack.saturated[lane, k])  # fmt: skip
            force_rms = measure_iteration(signals, out, energy, measures[lane, k])
            frozen[lane, k] = not learn[lane]
            take[lane] = learns and learn[lane]
            if learns:
                history[lane, k] = force_rms
                learn[lane] = learn[lane] and not should_stop(history[lane], k + 1, stop_tol)
        if learns:  # the memory learnt carries over, lane by lane
            for i in range(n):
                for r in range(3):
                    for lane in range(WIDTH):
                        if take[lane]:
                            memory[i, r, lane] = kept[i, r, lane]
