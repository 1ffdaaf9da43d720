"""The compiled inner loop: one iteration (one period) of robot, limb, sensing and controller.

Sampled-data simulation (design sections 5 and 8): at each control sample t_n = n Δt the
controller reads the measured state and interaction torque and computes τ, held over [t_n, t_n+1]
with the disturbance τ_d = a d_m,n [sin t_n, cos t_n]; the plant

    M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + τ_d + F(t, q, q̇)                               (4)

is integrated over the step by RK4 (or semi-implicit Euler) in ``substeps`` sub-steps, the limb's
F evaluated at every stage. Sensing: F raw at each sample; Ḟ from the dirty derivative
Ḟ ≈ (F − F_f)/τ_f, F_f ← F_f + (1 − e^(−Δt/τ_f))(F − F_f) with the bumpless start
F_f(0) = F(0) − τ_f Ḟ_kd(0), so the estimate begins on the target's slope (``sensing.filter_start
= slope``; ``measured`` is the earlier F_f(0) = F(0), which makes Ḟ(0) = 0 and ẇ(0) = −Ḟ_kd(0) at
every iteration, an error no learning removes); optional encoder noise on q, q̇ then from
filtered differences. The controller's command passes the actuator limit ``robot.torque_max``
(see :mod:`.controllers`); each sample records whether a joint saturated.

The iteration stops early, marked diverged, when the state becomes non-finite or |q| > 10³ rad or
|q̇| > 10⁵ rad/s.

Everything travels as named records, read by field name in the compiled code: the robot
(:class:`~rehab_dashboard.core.dynamics.Robot`), the limb
(:class:`~rehab_dashboard.core.limb.Limb`), the controller's gains
(:class:`~rehab_dashboard.core.controllers.Gains`), the time table (:class:`TimeTable`), the
iteration's settings (:class:`Trial`), the learning memory (:class:`Memory`) and the per-sample
output (:class:`Samples`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from rehab_dashboard.core.controllers import ILIC, Gains
from rehab_dashboard.core.dynamics import (
    Robot,
    shifted_sincos,
)
from rehab_dashboard.core.jit import njit
from rehab_dashboard.core.limb import Limb, spasm_weights
from rehab_dashboard.core.plant import (
    RK4,
    SEMI_IMPLICIT_EULER,
    TimeTable,
    acceleration,
    limb_force_row,
    step_from,
    table_row,
)
from rehab_dashboard.core.reference import CONSTANT, desired_trajectory, target_profile
from rehab_dashboard.core.sample import (
    Q_LIMIT,
    QDOT_LIMIT,
    bounded,
    command,
    filter_start,
    force_rates,
    held_input,
)

__all__ = [
    "QDOT_LIMIT",
    "Q_LIMIT",
    "RK4",
    "SEMI_IMPLICIT_EULER",
    "TRIG_ANCHOR",
    "Memory",
    "Samples",
    "TimeTable",
    "Trial",
    "TrialEnd",
    "empty_memory",
    "empty_samples",
    "run_trial",
    "time_table",
]

TRIG_ANCHOR = 32
"""Every TRIG_ANCHOR-th sample takes the sines and cosines of q1 and q2 from the C library; the
others from those at the previous step's start
(:func:`~rehab_dashboard.core.dynamics.shifted_sincos`, a few ulps from the library's)."""


class Trial(NamedTuple):
    """The settings of one iteration of one controller."""

    controller: int
    """The controller's kernel code (``ControllerSpec.code``, :mod:`.controllers`)."""
    amplitude: float
    """This iteration's target amplitude A_k [N·m]."""
    nominal: float
    """The therapist's F_0d amplitude, which the limb's voluntary effort follows [N·m]."""
    dt: float
    """Control period Δt [s]."""
    integrator: int
    """:data:`RK4` or :data:`SEMI_IMPLICIT_EULER`."""
    substeps: int
    """Integrator sub-steps per control step."""
    filter_tau: float
    """Time constant τ_f of the dirty derivative of F [s]."""
    filter_slope: bool
    """Start the force filter on the target's slope, F_f(0) = F(0) − τ_f Ḟ_kd(0) (else F(0))."""
    torque_max: float
    """Actuator limit per joint (inf: none) [N·m]."""
    disturbance: float
    """Scale of τ_d [N·m]."""
    learn: bool
    """Whether the learning memory may grow (false: the learning stop)."""


class Memory(NamedTuple):
    """ILIC's learning memory, indexed by the sample of the period."""

    sigma: np.ndarray
    """σ̂ (eq. 6), ``(n,)`` [mixed (eq. 3)]."""
    ff: np.ndarray
    """The feedforward ς̂ (R4), ``(n, 2)`` [1/s²]."""


class Samples(NamedTuple):
    """The per-sample output of :func:`run_trial`, one array per signal (``(n, 2)`` or ``(n,)``).

    The fields are those of :class:`~rehab_dashboard.core.simulation.Trace` recorded by the
    kernel, with the same names and units.
    """

    q: np.ndarray
    """Joint angles, ``(n, 2)`` [rad]."""
    qdot: np.ndarray
    """Joint speeds, ``(n, 2)`` [rad/s]."""
    F: np.ndarray
    """Measured interaction torque, ``(n, 2)`` [N·m]."""
    Fkd: np.ndarray
    """Target interaction torque F_kd, ``(n, 2)`` [N·m]."""
    tau: np.ndarray
    """Control torque τ, ``(n, 2)`` [N·m]."""
    w: np.ndarray
    """Impedance error w (eq. 14), ``(n, 2)`` [mixed (eq. 3)]."""
    wdot: np.ndarray
    """Its rate ẇ (eq. 15), ``(n, 2)`` [mixed (eq. 3)]."""
    sigma: np.ndarray
    """σ̂_k used at each sample (eq. 6; 0 for the impedance controller), ``(n,)``."""
    saturated: np.ndarray
    """1 where the joint's command was clipped at the actuator limit, else 0, ``(n, 2)``."""


class TrialEnd(NamedTuple):
    """What :func:`run_trial` returns besides the arrays it fills."""

    samples: int
    """Samples recorded."""
    energy: float
    """E_k = Σ ½(wᵀK_P w + ẇᵀMẇ) Δt [mixed (eq. 3)]."""
    diverged: bool
    """Whether the iteration stopped early, diverged."""


def empty_samples(n: int) -> Samples:
    """Uninitialised output arrays for ``n`` samples: the signals of design section 7."""
    return Samples(*(np.empty(n) if f == "sigma" else np.empty((n, 2)) for f in Samples._fields))


def empty_memory(n: int, *, zeros: bool = False) -> Memory:
    """A learning memory σ̂, ς̂ (eq. 6) of ``n`` samples, uninitialised or, with ``zeros``, the
    first iteration's (zeros)."""
    make = np.zeros if zeros else np.empty
    return Memory(sigma=make(n), ff=make((n, 2)))


def time_table(
    samples: int, dt: float, substeps: int, kind: int, spasm_start: float, spasm_duration: float
) -> TimeTable:
    """The inputs (design sections 3, 4) at every half sub-step t_i = i h/2, h = Δt/substeps [s],
    of an iteration of ``samples`` control samples, ``dt`` = Δt [s] apart, each integrated in
    ``substeps`` sub-steps; ``kind`` is the target's code
    (:func:`~rehab_dashboard.core.reference.target_code`), ``spasm_start`` and
    ``spasm_duration`` [s] place the spasm within the iteration.

    q_d, q̇_d, q̈_d (:func:`~rehab_dashboard.core.reference.desired_trajectory`), the target
    profile p(t) and ṗ(t) (F_kd = A_k p) and the spasm's raised-cosine weight w(t)
    (:func:`~rehab_dashboard.core.limb.spasm_weights`), and at the control samples the direction
    [sin t_n, cos t_n] of τ_d (design section 5). They are the same at every iteration, so a
    session builds them once and the kernel only reads them.
    """
    t = np.arange(2 * samples * substeps + 1) * (dt / substeps / 2.0)
    t_n = np.arange(samples) * dt
    qd, qd_dot, qd_ddot = desired_trajectory(t)
    p, p_dot = target_profile(t, "constant" if kind == CONSTANT else "sinusoidal")
    return TimeTable(
        qd=np.ascontiguousarray(qd, dtype=np.float64),
        qd_dot=np.ascontiguousarray(qd_dot, dtype=np.float64),
        qd_ddot=np.ascontiguousarray(qd_ddot, dtype=np.float64),
        p=np.ascontiguousarray(p, dtype=np.float64),
        p_dot=np.ascontiguousarray(p_dot, dtype=np.float64),
        spasm=np.ascontiguousarray(spasm_weights(t, spasm_start, spasm_duration)),
        wave=np.stack([np.sin(t_n), np.cos(t_n)], axis=1),
    )


@njit(nogil=True)
def run_trial(
    trial: Trial,
    robot: Robot,
    limb: Limb,
    gains: Gains,
    table: TimeTable,
    x0: np.ndarray,
    draws: np.ndarray,
    noise: np.ndarray,
    memory: Memory,
    out: Samples,
    next_memory: Memory,
) -> TrialEnd:
    """Run one iteration (eq. 4, design sections 5, 7, 8); fill ``out`` and ``next_memory``.

    ``trial`` holds the iteration's settings, ``robot``, ``limb`` and ``gains`` the robot, the limb
    and the controller's gains; ``table`` is :func:`time_table`'s; ``x0`` the state
    S(0) = [q1, q̇1, q2, q̇2]; ``draws`` the disturbance draws d_m,n of this iteration, ``noise``
    the encoder noise (samples × 2, or 0 × 2 for none); ``memory`` is ILIC's σ̂_{k−1}, ς̂_{k−1}.
    Returns the samples recorded, the energy E_k = Σ ½(wᵀK_P w + ẇᵀMẇ) Δt and whether the
    iteration diverged.
    """
    n_samples = draws.shape[0]
    s1, s2, s3, s4 = x0[0], x0[1], x0[2], x0[3]  # the plant's state [q1, q̇1, q2, q̇2]
    dt = trial.dt
    filter_tau = trial.filter_tau
    substeps = trial.substeps
    nominal = trial.nominal
    amplitude = trial.amplitude
    torque_max = trial.torque_max
    alpha = 1.0 - math.exp(-dt / filter_tau)
    inv_tau = 1.0 / filter_tau  # a product per sample instead of a division
    has_noise = noise.shape[0] > 0
    h = dt / substeps
    energy = 0.0
    f_filt1 = 0.0
    f_filt2 = 0.0
    qm_prev1 = 0.0
    qm_prev2 = 0.0
    v1 = s2
    v2 = s4
    sn1 = cs1 = sn2 = cs2 = p1 = p2 = 0.0
    for n in range(n_samples):
        i0 = 2 * n * substeps
        q1, qd1, q2, qd2 = s1, s2, s3, s4
        # -- sensing (design section 5) -----------------------------------------------------
        f1, f2 = limb_force_row(table, i0, q1, qd1, q2, qd2, limb, nominal)
        if n % TRIG_ANCHOR == 0:
            sn1, cs1, sn2, cs2 = math.sin(q1), math.cos(q1), math.sin(q2), math.cos(q2)
        else:  # from those at the last sub-step's start, the angles a small step away
            sn1, cs1 = shifted_sincos(sn1, cs1, p1, q1 - p1)
            sn2, cs2 = shifted_sincos(sn2, cs2, p2, q2 - p2)
        fkd = amplitude * table.p[i0]
        fkd_dot = amplitude * table.p_dot[i0]
        if n == 0:
            f_filt1, f_filt2 = filter_start(f1, f2, fkd_dot, filter_tau, trial.filter_slope)
        fdot1, fdot2, f_filt1, f_filt2 = force_rates(f1, f2, f_filt1, f_filt2, alpha, inv_tau)
        if has_noise:
            m1 = q1 + noise[n, 0]
            m2 = q2 + noise[n, 1]
            if n > 0:
                v1 += alpha * ((m1 - qm_prev1) / dt - v1)
                v2 += alpha * ((m2 - qm_prev2) / dt - v2)
            qm_prev1, qm_prev2 = m1, m2
            mq1, mq2, mv1, mv2 = m1, m2, v1, v2
            msn2, mcs2 = math.sin(m2), math.cos(m2)
        else:
            mq1, mq2, mv1, mv2 = q1, q2, qd1, qd2
            msn2, mcs2 = sn2, cs2
        # -- errors and control (eqs. 1, 5, 14, 15) -------------------------------------------
        ilic = trial.controller == ILIC
        mcs1 = math.cos(mq1) if has_noise and not ilic else cs1
        c12 = 0.0 if ilic else math.cos(mq1 + mq2)  # the impedance controller's gravity term
        x1, x2 = table.qd[i0, 0] - mq1, table.qd[i0, 1] - mq2
        xd1, xd2 = table.qd_dot[i0, 0] - mv1, table.qd_dot[i0, 1] - mv2
        cmd = command(
            trial.controller, x1, x2, xd1, xd2, fkd, fkd_dot, f1, f2, fdot1, fdot2,
            table.qd_ddot[i0, 0], table.qd_ddot[i0, 1], msn2, mcs2, mv1, mv2, mcs1, c12,
            memory.sigma[n], memory.ff[n, 0], memory.ff[n, 1], trial.learn, gains, robot,
            torque_max, dt,
        )  # fmt: skip
        tau1, tau2, sigma, w1, w2, wd1, wd2 = (
            cmd.tau1,
            cmd.tau2,
            cmd.sigma,
            cmd.w1,
            cmd.w2,
            cmd.wd1,
            cmd.wd2,
        )
        if ilic:
            next_memory.sigma[n] = sigma
            next_memory.ff[n, 0] = cmd.ff1
            next_memory.ff[n, 1] = cmd.ff2
        out.q[n, 0], out.q[n, 1], out.qdot[n, 0], out.qdot[n, 1] = q1, q2, qd1, qd2
        out.F[n, 0], out.F[n, 1], out.Fkd[n, 0], out.Fkd[n, 1] = f1, f2, fkd, fkd
        out.tau[n, 0], out.tau[n, 1] = tau1, tau2
        out.w[n, 0], out.w[n, 1], out.wdot[n, 0], out.wdot[n, 1] = w1, w2, wd1, wd2
        out.sigma[n] = sigma
        out.saturated[n, 0] = 1.0 if cmd.sat1 else 0.0
        out.saturated[n, 1] = 1.0 if cmd.sat2 else 0.0
        energy += cmd.energy
        if not (math.isfinite(tau1) and math.isfinite(tau2)):
            return TrialEnd(n, energy, True)
        # -- plant, τ and τ_d held over the step ----------------------------------------------
        u1, u2 = held_input(tau1, tau2, trial.disturbance, draws[n], table.wave[n, 0],
                            table.wave[n, 1])  # fmt: skip
        # the first stage is at the sample's state: its F and its sines and cosines are known
        a1, a2 = acceleration(qd1, qd2, sn1, cs1, sn2, cs2, u1 + f1, u2 + f2, robot)
        for j in range(substeps):
            p1, p2 = s1, s3
            if j > 0:  # a sub-step's start: its F, sines and cosines
                sn1, cs1, sn2, cs2 = math.sin(s1), math.cos(s1), math.sin(s3), math.cos(s3)
                g1, g2 = limb_force_row(table, i0 + 2 * j, s1, s2, s3, s4, limb, nominal)
                a1, a2 = acceleration(s2, s4, sn1, cs1, sn2, cs2, u1 + g1, u2 + g2, robot)
            s1, s2, s3, s4 = step_from(
                table_row(table, i0 + 2 * j + 1), table_row(table, i0 + 2 * j + 2), s1, s2, s3,
                s4, a1, a2, sn1, cs1, sn2, cs2, u1, u2, h, robot, limb, nominal,
                trial.integrator, True,
            )  # fmt: skip
        if not bounded(s1, s2, s3, s4):  # False for a non-finite state too
            return TrialEnd(n + 1, energy, True)
    return TrialEnd(n_samples, energy, False)
