"""Many runs of one controller side by side, as vector instructions (design section 8).

A cohort runs thousands of sessions that differ only in their patients. The runs of one
controller whose settings agree (the robot, the period's time table, the step, the integrator,
the sensing filter, the actuator limit, the disturbance's scale and the number of iterations)
and that differ only in the limb, the gains, the target amplitude, the start state and the
draws run here together, one *lane* each: every sample of :func:`trial_lanes` is one loop over the
lanes, which the compiler turns into vector instructions (8 lanes at a time with AVX-512), where
:func:`~rehab_dashboard.core.kernel.run_trial` runs one lane at a time.

The arithmetic of a lane is :func:`~rehab_dashboard.core.kernel.run_trial`'s, operation for
operation, with the same functions: its results are the same to the bit
(``tests/test_lanes.py``). Two things differ in how they are reached, not in their values:

- the time table's inputs of a sample are read once for all lanes (:func:`~.plant.table_row`);
- a call to the C library cannot be a vector instruction, so the C library's sines and cosines
  (every :data:`~.kernel.TRIG_ANCHOR`-th sample, and cos(q1 + q2) of the traditional
  controller's gravity term) are taken for all lanes in a loop of their own before the sample,
  and an angle step past :data:`~.dynamics.SHIFT_MAX` gives NaN
  (:func:`~.dynamics.near_sincos`) instead of the C library's value. Such a step only comes
  with a fast, diverging arm; a lane whose run diverged, for that or any reason, is marked, and
  its whole run is repeated by :func:`~rehab_dashboard.core.iterations.run_iterations`.

A controller's iterations over the lanes are :mod:`.lane_iterations`'.

Lanes run without encoder noise and with one integrator sub-step per sample; other runs take
:func:`~rehab_dashboard.core.iterations.run_iterations` (:func:`lanes_apply`).
"""

from __future__ import annotations

import math

import numpy as np

from rehab_dashboard.core.controllers import ILIC, Gains
from rehab_dashboard.core.dynamics import (
    Robot,
    near_sincos,
)
from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.kernel import TRIG_ANCHOR, Samples, Trial
from rehab_dashboard.core.limb import Limb
from rehab_dashboard.core.plant import TimeTable, acceleration, limb_force_of, step_from, table_row
from rehab_dashboard.core.sample import bounded, command, filter_start, force_rates, held_input

__all__ = [
    "GAINS",
    "LIMB",
    "STATE",
    "WIDTH",
    "lane_end",
    "lane_inputs",
    "start_iteration",
    "trial_lanes",
]

WIDTH = 16
"""Lanes of one call: two vectors of AVX-512, four of AVX2. A constant of the compiled code, so
that the rows of the working vector are a known distance apart and the compiler can prove that
a lane's loads and stores do not meet another's (fewer runs are padded)."""

LIMB = 10
"""Rows of a lane's limb in :func:`~.lane_iterations.run_lanes`' inputs: the fields of
:class:`~rehab_dashboard.core.limb.Limb` in order (``spasm`` as 0 or 1)."""
GAINS = 12
"""Rows of a lane's gains: the fields of :class:`~rehab_dashboard.core.controllers.Gains` in
order (the flags as 0 or 1)."""

# rows of the lanes' working matrix: the state, then the inputs, then one sample's records
_Q1, _V1, _Q2, _V2, _SN1, _CS1, _SN2, _CS2, _P1, _P2, _FF1, _FF2, _E, _BAD = range(14)
_LIMB = 14
_GAIN = _LIMB + LIMB
_AMP, _NOM, _LEARN, _DRAW, _MS, _MF1, _MF2, _C12 = range(_GAIN + GAINS, _GAIN + GAINS + 8)
_REC = _C12 + 1
# one sample's records: q, q̇, F, F_kd, τ, w, ẇ, σ̂, saturated, then the memory σ̂, ς̂ kept
_RQ1, _RQ2, _RV1, _RV2, _RF1, _RF2, _RFKD, _RT1, _RT2, _RW1, _RW2 = range(_REC, _REC + 11)
_RWD1, _RWD2, _RSIG, _RS1, _RS2, _RN1, _RN2 = range(_REC + 11, _REC + 18)
STATE = _REC + 18
"""Rows of the lanes' working matrix."""


@njit(inline="always")
def _row(x: np.ndarray, row: int, lane: int) -> float:
    """Row ``row`` of lane ``lane`` in the working vector ``x``."""
    return x[row * WIDTH + lane]  # type: ignore[no-any-return]


@njit(inline="always")
def start_iteration(
    x: np.ndarray, lane: int, start: np.ndarray, rom: float, effort: float, spasm: bool,
    learn: bool,
) -> None:  # fmt: skip
    """Set lane ``lane`` of the working vector ``x`` for an iteration: the state S(0)
    ``start`` ``(4,)`` [rad, rad/s], the limb's ``rom`` and ``effort`` [1] and ``spasm``, and
    whether it learns (``learn``).

    Design sections 4 and 8.
    """
    for r in range(4):
        x[r * WIDTH + lane] = start[r]
    x[(_LIMB + 2) * WIDTH + lane] = rom
    x[(_LIMB + 3) * WIDTH + lane] = effort
    x[(_LIMB + 4) * WIDTH + lane] = 1.0 if spasm else 0.0
    x[_LEARN * WIDTH + lane] = 1.0 if learn else 0.0


@njit(inline="always")
def lane_end(x: np.ndarray, lane: int) -> tuple[float, bool]:
    """(E_k, whether the run diverged) of lane ``lane`` of the working vector ``x`` after
    :func:`trial_lanes`.

    Design section 8 (E_k of design section 7).
    """
    return x[_E * WIDTH + lane], x[_BAD * WIDTH + lane] != 0.0


@njit(inline="always")
def _limb(x: np.ndarray, lane: int) -> Limb:
    r = _LIMB
    return Limb(_row(x, r, lane), _row(x, r + 1, lane), _row(x, r + 2, lane),
                _row(x, r + 3, lane), _row(x, r + 4, lane) != 0.0, _row(x, r + 5, lane),
                _row(x, r + 6, lane), _row(x, r + 7, lane), _row(x, r + 8, lane),
                _row(x, r + 9, lane))  # fmt: skip


@njit(inline="always")
def _gains(x: np.ndarray, lane: int) -> Gains:
    r = _GAIN
    return Gains(_row(x, r, lane), _row(x, r + 1, lane), _row(x, r + 2, lane),
                 _row(x, r + 3, lane), _row(x, r + 4, lane), _row(x, r + 5, lane) != 0.0,
                 _row(x, r + 6, lane), _row(x, r + 7, lane), _row(x, r + 8, lane),
                 _row(x, r + 9, lane), _row(x, r + 10, lane),
                 _row(x, r + 11, lane) != 0.0)  # fmt: skip


@njit(nogil=True)
def trial_lanes(
    trial: Trial, robot: Robot, table: TimeTable, x: np.ndarray, n_samples: int,
    draws: np.ndarray, memory: np.ndarray, kept: np.ndarray, stack: Samples, k: int,
) -> None:  # fmt: skip
    """One iteration of every lane: :func:`~rehab_dashboard.core.kernel.run_trial`'s loop
    (without encoder noise, one sub-step a sample), the lanes side by side (eq. 4, design
    sections 5, 7 and 8), of ``n_samples`` samples, with the settings ``trial``, the robot
    ``robot`` and the time table ``table`` the lanes share, as iteration ``k`` (its rows of
    ``stack``).

    ``x`` is :func:`lane_inputs`' working vector (``(STATE · WIDTH,)``, row r of lane j at
    r · WIDTH + j): its state rows hold S(0) (:func:`start_iteration`), its input rows the
    limb, the gains, A_k, F_0d and whether each lane learns; on return its state rows hold the
    last state, its energy row E_k and its bad row 1 for a lane whose run diverged
    (:func:`lane_end`). ``draws`` ``(n, lanes)``; ``memory`` ``(n, 3, lanes)`` is σ̂_{k−1},
    ς̂_{k−1}; ``kept`` is filled with σ̂_k, ς̂_k; the rows ``[lane, k]`` of ``stack`` with the
    samples' q, q̇, F, F_kd, τ, w, ẇ, σ̂ and saturated.
    """
    dt = trial.dt
    filter_tau = trial.filter_tau
    alpha = 1.0 - math.exp(-dt / filter_tau)
    inv_tau = 1.0 / filter_tau
    torque_max = trial.torque_max
    disturbance = trial.disturbance
    ilic = trial.controller == ILIC
    slope = trial.filter_slope
    h = dt
    # the stack's fields as flat rows (one index a store, not four)
    rq, rv, rf, rk = (stack.q.reshape(-1), stack.qdot.reshape(-1), stack.F.reshape(-1),
                      stack.Fkd.reshape(-1))  # fmt: skip
    rt, rw, rwd = stack.tau.reshape(-1), stack.w.reshape(-1), stack.wdot.reshape(-1)
    rsig, rsat = stack.sigma.reshape(-1), stack.saturated.reshape(-1)
    lane_pairs = stack.q.shape[1] * stack.q.shape[2] * 2  # a lane's values of a 2-column field
    for lane in range(WIDTH):
        x[_E * WIDTH + lane] = 0.0
        x[_BAD * WIDTH + lane] = 0.0
        x[_P1 * WIDTH + lane] = 0.0
        x[_P2 * WIDTH + lane] = 0.0
    for n in range(n_samples):
        i0 = 2 * n
        now, half, end = table_row(table, i0), table_row(table, i0 + 1), table_row(table, i0 + 2)
        p, p_dot = table.p[i0], table.p_dot[i0]
        qd1, qd2 = table.qd[i0, 0], table.qd[i0, 1]
        qv1, qv2 = table.qd_dot[i0, 0], table.qd_dot[i0, 1]
        qa1, qa2 = table.qd_ddot[i0, 0], table.qd_ddot[i0, 1]
        wave1, wave2 = table.wave[n, 0], table.wave[n, 1]
        anchor = n % TRIG_ANCHOR == 0
        # the C library's values, for all lanes before the sample (no vector form)
        for lane in range(WIDTH):
            q1, q2 = x[_Q1 * WIDTH + lane], x[_Q2 * WIDTH + lane]
            if anchor:
                x[_SN1 * WIDTH + lane], x[_CS1 * WIDTH + lane] = math.sin(q1), math.cos(q1)
                x[_SN2 * WIDTH + lane], x[_CS2 * WIDTH + lane] = math.sin(q2), math.cos(q2)
            if not ilic:
                x[_C12 * WIDTH + lane] = math.cos(q1 + q2)
            x[_DRAW * WIDTH + lane] = draws[n, lane]
            x[_MS * WIDTH + lane] = memory[n, 0, lane]
            x[_MF1 * WIDTH + lane] = memory[n, 1, lane]
            x[_MF2 * WIDTH + lane] = memory[n, 2, lane]
        for lane in range(WIDTH):
            limb = _limb(x, lane)
            gains = _gains(x, lane)
            amplitude, nominal = x[_AMP * WIDTH + lane], x[_NOM * WIDTH + lane]
            q1, v1, q2, v2 = (
                x[_Q1 * WIDTH + lane],
                x[_V1 * WIDTH + lane],
                x[_Q2 * WIDTH + lane],
                x[_V2 * WIDTH + lane],
            )
            sn1, cs1, sn2, cs2 = (
                x[_SN1 * WIDTH + lane],
                x[_CS1 * WIDTH + lane],
                x[_SN2 * WIDTH + lane],
                x[_CS2 * WIDTH + lane],
            )
            if not anchor:
                sn1, cs1 = near_sincos(sn1, cs1, q1 - x[_P1 * WIDTH + lane])
                sn2, cs2 = near_sincos(sn2, cs2, q2 - x[_P2 * WIDTH + lane])
            # -- sensing ---------------------------------------------------------------------
            f1, f2 = limb_force_of(now, q1, v1, q2, v2, limb, nominal)
            fkd = amplitude * p
            fkd_dot = amplitude * p_dot
            f_filt1, f_filt2 = x[_FF1 * WIDTH + lane], x[_FF2 * WIDTH + lane]
            if n == 0:  # every store of the loop is made whatever the branches (vector form)
                f_filt1, f_filt2 = filter_start(f1, f2, fkd_dot, filter_tau, slope)
            fdot1, fdot2, f_filt1, f_filt2 = force_rates(f1, f2, f_filt1, f_filt2, alpha, inv_tau)
            x[_FF1 * WIDTH + lane], x[_FF2 * WIDTH + lane] = f_filt1, f_filt2
            # -- errors and control (eqs. 1, 5, 14, 15) ---------------------------------------
            cmd = command(
                trial.controller, qd1 - q1, qd2 - q2, qv1 - v1, qv2 - v2, fkd, fkd_dot, f1, f2,
                fdot1, fdot2, qa1, qa2, sn2, cs2, v1, v2, cs1, x[_C12 * WIDTH + lane],
                _row(x, _MS, lane), _row(x, _MF1, lane), _row(x, _MF2, lane),
                _row(x, _LEARN, lane) != 0.0, gains, robot, torque_max, dt,
            )  # fmt: skip
            tau1, tau2 = cmd.tau1, cmd.tau2
            (
                x[_RQ1 * WIDTH + lane],
                x[_RQ2 * WIDTH + lane],
                x[_RV1 * WIDTH + lane],
                x[_RV2 * WIDTH + lane],
            ) = q1, q2, v1, v2
            x[_RF1 * WIDTH + lane], x[_RF2 * WIDTH + lane], x[_RFKD * WIDTH + lane] = f1, f2, fkd
            x[_RT1 * WIDTH + lane], x[_RT2 * WIDTH + lane] = tau1, tau2
            (
                x[_RW1 * WIDTH + lane],
                x[_RW2 * WIDTH + lane],
                x[_RWD1 * WIDTH + lane],
                x[_RWD2 * WIDTH + lane],
            ) = cmd.w1, cmd.w2, cmd.wd1, cmd.wd2
            x[_RSIG * WIDTH + lane] = cmd.sigma
            x[_RN1 * WIDTH + lane], x[_RN2 * WIDTH + lane] = cmd.ff1, cmd.ff2
            x[_RS1 * WIDTH + lane] = 1.0 if cmd.sat1 else 0.0
            x[_RS2 * WIDTH + lane] = 1.0 if cmd.sat2 else 0.0
            x[_E * WIDTH + lane] += cmd.energy
            bad = not (math.isfinite(tau1) and math.isfinite(tau2))
            # -- plant, τ and τ_d held over the step -----------------------------------------
            u1, u2 = held_input(tau1, tau2, disturbance, x[_DRAW * WIDTH + lane], wave1, wave2)
            a1, a2 = acceleration(v1, v2, sn1, cs1, sn2, cs2, u1 + f1, u2 + f2, robot)
            s1, s2, s3, s4 = step_from(half, end, q1, v1, q2, v2, a1, a2, sn1, cs1, sn2, cs2,
                                       u1, u2, h, robot, limb, nominal, trial.integrator,
                                       False)  # fmt: skip
            bad = bad or not bounded(s1, s2, s3, s4)
            x[_BAD * WIDTH + lane] = 1.0 if bad else x[_BAD * WIDTH + lane]
            x[_P1 * WIDTH + lane], x[_P2 * WIDTH + lane] = q1, q2
            (
                x[_SN1 * WIDTH + lane],
                x[_CS1 * WIDTH + lane],
                x[_SN2 * WIDTH + lane],
                x[_CS2 * WIDTH + lane],
            ) = sn1, cs1, sn2, cs2
            (
                x[_Q1 * WIDTH + lane],
                x[_V1 * WIDTH + lane],
                x[_Q2 * WIDTH + lane],
                x[_V2 * WIDTH + lane],
            ) = s1, s2, s3, s4
        pair = (k * n_samples + n) * 2  # the sample's place in a lane's rows of two columns
        for lane in range(WIDTH):  # the records to each lane's own rows, sample after sample
            at = lane * lane_pairs + pair
            rq[at], rq[at + 1] = x[_RQ1 * WIDTH + lane], x[_RQ2 * WIDTH + lane]
            rv[at], rv[at + 1] = x[_RV1 * WIDTH + lane], x[_RV2 * WIDTH + lane]
            rf[at], rf[at + 1] = x[_RF1 * WIDTH + lane], x[_RF2 * WIDTH + lane]
            rk[at] = rk[at + 1] = x[_RFKD * WIDTH + lane]
            rt[at], rt[at + 1] = x[_RT1 * WIDTH + lane], x[_RT2 * WIDTH + lane]
            rw[at], rw[at + 1] = x[_RW1 * WIDTH + lane], x[_RW2 * WIDTH + lane]
            rwd[at], rwd[at + 1] = x[_RWD1 * WIDTH + lane], x[_RWD2 * WIDTH + lane]
            rsig[at // 2] = x[_RSIG * WIDTH + lane]
            rsat[at], rsat[at + 1] = x[_RS1 * WIDTH + lane], x[_RS2 * WIDTH + lane]
            kept[n, 0, lane] = x[_RSIG * WIDTH + lane]
            kept[n, 1, lane] = x[_RN1 * WIDTH + lane]
            kept[n, 2, lane] = x[_RN2 * WIDTH + lane]


def lane_inputs(
    limbs: list[Limb], gains: list[Gains], amplitudes: list[tuple[float, float]]
) -> np.ndarray:
    """The working vector of :func:`trial_lanes`, ``(STATE · WIDTH,)``, with each lane's limb
    (its fields but rom, effort and spasm, set per iteration by :func:`start_iteration`), gains
    and (A, F_0d) amplitudes [N·m] in their rows.

    ``limbs``, ``gains`` and ``amplitudes`` hold one entry per lane, :data:`WIDTH` each.
    Design sections 4, 7 and 8.
    """
    x = np.zeros((STATE, WIDTH))
    x[_LIMB : _LIMB + LIMB] = np.array([[float(v) for v in limb] for limb in limbs]).T
    x[_GAIN : _GAIN + GAINS] = np.array([[float(v) for v in g] for g in gains]).T
    x[_AMP : _NOM + 1] = np.array(amplitudes, dtype=np.float64).T
    return x.reshape(-1)
