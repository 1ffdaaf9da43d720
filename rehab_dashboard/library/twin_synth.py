"""Synthetic recordings: a simulated session logged as a clinic's robot would log it.

A known patient (the config's limb) is simulated with ILIC; its traces are then sampled at the
logger's rate and given the logger's noise (encoders on q, the speed estimate on q̇, the torque
sensor on F) from their own seeded generator, and kept with the target F_kd. Fitting a twin to
such a recording must give back the patient's parameters: the tests and ``benchmarks/bench_twin.py``
measure how often the 95 % intervals hold them.
"""

from __future__ import annotations

import hashlib

import numpy as np

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.controllers import LEARNER
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.library.recording import RecordedRepetition, Recording
from rehab_dashboard.library.scenarios import scenario_config

__all__ = ["CASE_LEVELS", "synthetic_case", "synthetic_recording"]

CASE_LEVELS = (0.2, 0.4, 0.6, 0.8, 1.0)
"""The recovery levels :func:`synthetic_case` cycles through."""


def synthetic_recording(
    cfg: Config,
    *,
    seed: int = 0,
    rate_hz: float | None = None,
    angle_noise: float | None = None,
    speed_noise: float = 0.01,
    torque_noise: float = 0.01,
) -> Recording:
    """The run of ``cfg``'s first learning controller (ILIC, :data:`LEARNER`) logged with noise,
    as a :class:`Recording` (SI units).

    ``rate_hz``: the logger's rate (None: every control sample); ``angle_noise`` [rad] (None:
    ``sensing.encoder_noise``, what the controller's encoders see), ``speed_noise`` [rad/s] and
    ``torque_noise`` [N·m]: standard deviations of the logger's white noise, drawn from
    ``numpy.random.default_rng`` of ``seed``.
    """
    run = run_session(cfg, [LEARNER]).runs[LEARNER]
    rng = np.random.default_rng(seed)
    sd_q = cfg.sensing.encoder_noise if angle_noise is None else angle_noise
    reps = []
    row = 2
    digest = hashlib.sha256(f"{cfg.to_mapping()!r} {seed} {rate_hz} {sd_q} {speed_noise}".encode())
    for it in run.iterations:
        tr = it.trace
        step = 1 if rate_hz is None else max(1, round(1.0 / (rate_hz * (tr.t[1] - tr.t[0]))))
        idx = np.arange(0, tr.t.size, step)
        n = idx.size
        q = tr.q[idx] + rng.normal(0.0, sd_q, (n, 2)) if sd_q > 0 else tr.q[idx].copy()
        qdot = tr.qdot[idx] + rng.normal(0.0, speed_noise, (n, 2))
        f = tr.F[idx] + rng.normal(0.0, torque_noise, (n, 2))
        reps.append(
            RecordedRepetition(
                k=it.k,
                t=tr.t[idx].copy(),
                q=q,
                qdot=qdot,
                F=f,
                Fkd=tr.Fkd[idx].copy(),
                first_row=row,
            )
        )
        row += n
    return Recording(
        source=f"synthetic seed {seed}",
        source_sha256=digest.hexdigest(),
        units={"t": "s", "q1": "rad", "q2": "rad", "F1": "N·m", "F2": "N·m"},
        qdot_recorded=True,
        repetitions=tuple(reps),
    )


def synthetic_case(
    i: int, *, repetitions: int = 12, encoder_noise: float = 1e-3
) -> tuple[Config, Recording, dict[str, float]]:
    """Case ``i`` of the twin's benchmark: a known patient, its recording, its parameters.

    The recovery level cycles through :data:`CASE_LEVELS` (rom = 0.4 + 0.6 r, e = r), the target
    alternates between constant and sinusoidal every five cases, the stiffness [N·m/rad] and
    damping [N·m·s/rad] are drawn uniformly from [15, 60] and [0.2, 1] with
    ``numpy.random.default_rng(i)``; encoder noise ``encoder_noise`` [rad] on the controller
    and the logger, the disturbance on, ``repetitions`` repetitions logged at 1 kHz.
    """
    rng = np.random.default_rng(i)
    r = CASE_LEVELS[i % len(CASE_LEVELS)]
    scenario = "paper-constant-force" if (i // len(CASE_LEVELS)) % 2 else "paper-variable-force"
    k, b = float(rng.uniform(15.0, 60.0)), float(rng.uniform(0.2, 1.0))
    cfg = scenario_config(scenario).with_overrides(
        {
            "limb.recovery": r, "limb.stiffness": k, "limb.damping": b,
            "sensing.encoder_noise": encoder_noise, "disturbance.amplitude": 1.0,
            "session.iterations": repetitions, "session.seed": i,
        }
    )  # fmt: skip
    truth = {"stiffness": k, "damping": b, "rom": 0.4 + 0.6 * r, "effort": r}
    return cfg, synthetic_recording(cfg, seed=1000 + i), truth
