"""The limb model of a twin: a recording's repetitions prepared for it, and its torque.

The model is design section 4, F = K_eff(q_h − q) + B(q̇_h − q̇) + e·F_0d, q_h = q_c + rom(q_d − q_c),
evaluated by the core's one implementation (:func:`~rehab_dashboard.core.limb_batch.limb_torques`)
for each repetition's limb record, with the fitted parameters put in it. F is affine in each
parameter taken alone (K, B, e multiply terms; q_h is affine in rom and in q_c), so a column of
the Jacobian is exactly F(θ_j = 1) − F(θ_j = 0), two evaluations of that same function
(:func:`columns`). The fit is :mod:`~rehab_dashboard.library.twin_solve`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.config.groups import LimbParams
from rehab_dashboard.core.limb import Limb, limb_model, limb_state, spasm_weights
from rehab_dashboard.core.limb_batch import limb_torques
from rehab_dashboard.core.reference import desired_trajectory, target_profile
from rehab_dashboard.library.recorded_target import RecordedTarget
from rehab_dashboard.library.recording import Recording

__all__ = [
    "BLOCK_S",
    "FIELDS",
    "FIT_KEYS",
    "RepData",
    "bounds",
    "columns",
    "model_torque",
    "prepare",
    "white_noise",
]

FIT_KEYS = ("stiffness", "damping", "rom", "effort", "rest1", "rest2")
"""The limb's parameters a fit may estimate (``limb.`` keys of the config)."""
FIELDS = {"stiffness": "stiffness", "damping": "damping", "rom": "rom", "effort": "effort",
          "rest1": "qc1", "rest2": "qc2", "spasm_gain": "spasm_gain"}  # fmt: skip
"""The field of :class:`~rehab_dashboard.core.limb.Limb` each key sets (``spasm_gain``: fitted
inside a repetition with a stiffness burst, :mod:`~rehab_dashboard.library.twin_spasm`)."""


@dataclass(frozen=True)
class RepData:
    """One repetition ready for the model: the recorded signals and the exercise's inputs."""

    k: int
    """The repetition's number in the recording."""
    t: np.ndarray
    """Time from the repetition's first sample, ``(n,)`` [s] (block means, as every signal)."""
    q: np.ndarray
    """Recorded joint angles, ``(n, 2)`` [rad]."""
    qdot: np.ndarray
    """Recorded joint speeds, ``(n, 2)`` [rad/s]."""
    F: np.ndarray
    """Recorded interaction torque, ``(n, 2)`` [N·m]."""
    qd: np.ndarray
    """Desired joint angles q_d, ``(n, 2)`` [rad]."""
    qd_dot: np.ndarray
    """Desired joint speeds q̇_d, ``(n, 2)`` [rad/s]."""
    f0: np.ndarray
    """The nominal target F_0d(t) [N·m] (what the effort multiplies)."""
    spasm: np.ndarray
    """The spasm's raised-cosine weight w(t), ``(n,)`` [1]."""
    limb: Limb
    """The limb of this repetition from the config (recovery schedule, spasm), before the fit."""
    noise_q: np.ndarray
    """The encoders' noise per joint in the block means [rad] (estimated from the raw q)."""
    noise_qdot: np.ndarray
    """The speed signal's noise per joint in the block means [rad/s]."""


def bounds(key: str) -> tuple[float, float, str]:
    """(low, high, unit) of ``limb.<key>`` (``key`` without ``limb.``): the config's own allowed
    range."""
    f = next(f for f in dataclasses.fields(LimbParams) if f.name == key)
    return float(f.metadata["lo"]), float(f.metadata["hi"]), str(f.metadata["unit"])


BLOCK_S = 0.05
"""The fit reads the recording in means over blocks of this length [s]."""


def _blocks(t: np.ndarray, block_s: float | None) -> int:
    """Samples per block for a repetition sampled at ``t`` (1: none)."""
    if block_s is None or t.size < 2:
        return 1
    fs = 1.0 / float(np.median(np.diff(t)))
    return max(1, min(round(block_s * fs), t.size // 10 or 1))


def white_noise(x: np.ndarray) -> np.ndarray:
    """The standard deviation per column of the white noise on a smooth signal ``x`` ``(n, 2)``.

    From the third differences, in which a smooth signal nearly vanishes and white noise of
    variance σ² has variance 20σ²; their median absolute value makes it robust to a jump.
    """
    if x.shape[0] < 8:
        return np.zeros(x.shape[1])
    d3 = np.diff(x, n=3, axis=0)
    return np.median(np.abs(d3), axis=0) / 0.6745 / math.sqrt(20.0)


def _mean_blocks(x: np.ndarray, m: int) -> np.ndarray:
    if m == 1:
        return np.ascontiguousarray(x, dtype=np.float64)
    n = (x.shape[0] // m) * m
    return np.ascontiguousarray(x[:n].reshape(n // m, m, *x.shape[1:]).mean(axis=1))


def prepare(
    recording: Recording,
    cfg: Config,
    target: RecordedTarget,
    *,
    block_s: float | None = BLOCK_S,
) -> list[RepData]:
    """Every repetition of ``recording`` with q_d, q̇_d, F_0d (from the ``target``) and the limb
    of ``cfg`` at that repetition.

    Every signal, recorded and desired, is averaged over consecutive blocks of ``block_s``
    (None: every sample as it is). The model is linear in the signals, so the blocks' mean torque
    obeys the model of the blocks' mean signals (exactly for a constant stiffness), while the
    sensors' noise, which in q and q̇ biases the stiffness and damping towards zero, falls by the
    block's length; the blocks do not overlap, so their noise stays independent.
    """
    n = len(recording.repetitions)
    out = []
    for i, rep in enumerate(recording.repetitions):
        qd, qd_dot, _ = desired_trajectory(rep.t)
        if target.profile == "recorded" and rep.Fkd is not None and target.amplitudes:
            f0 = rep.Fkd.mean(axis=1) * (target.nominal / target.amplitudes[i])
        else:
            f0 = target.nominal * target_profile(rep.t, target.profile)[0]
        p = cfg.limb
        state = limb_state(p, i + 1, n)
        m = _blocks(rep.t, block_s)
        out.append(
            RepData(
                k=rep.k,
                t=_mean_blocks(rep.t, m),
                q=_mean_blocks(rep.q, m),
                qdot=_mean_blocks(rep.qdot, m),
                F=_mean_blocks(rep.F, m),
                qd=_mean_blocks(qd, m),
                qd_dot=_mean_blocks(qd_dot, m),
                f0=_mean_blocks(f0, m),
                spasm=_mean_blocks(spasm_weights(rep.t, p.spasm_start, p.spasm_duration), m),
                limb=limb_model(p, state),
                noise_q=white_noise(rep.q) / math.sqrt(m),
                noise_qdot=white_noise(rep.qdot) / math.sqrt(m),
            )
        )
    return out


def _limb(rep: RepData, keys: Sequence[str], x: Sequence[float] | np.ndarray) -> Limb:
    values: dict[str, Any] = {FIELDS[k]: float(v) for k, v in zip(keys, x, strict=True)}
    return rep.limb._replace(**values)


def model_torque(rep: RepData, keys: Sequence[str], x: Sequence[float] | np.ndarray) -> np.ndarray:
    """F ``(n, 2)`` [N·m] of the limb of the repetition ``rep`` with ``keys`` set to ``x``
    (design section 4)."""
    return limb_torques(rep.q, rep.qdot, rep.qd, rep.qd_dot, rep.f0, rep.spasm, _limb(rep, keys, x))


def columns(rep: RepData, keys: Sequence[str], x: np.ndarray) -> np.ndarray:
    """∂F/∂θ_j ``(n, 2, p)`` of the repetition ``rep`` at ``x`` (the values of the ``keys`` θ):
    F(θ_j = 1) − F(θ_j = 0), exact since F is affine in each θ_j."""
    cols: list[np.ndarray] = []
    for j in range(len(keys)):
        one, zero = x.copy(), x.copy()
        one[j], zero[j] = 1.0, 0.0
        cols.append(model_torque(rep, keys, one) - model_torque(rep, keys, zero))
    return np.stack(cols, axis=-1)
