"""The recovery evaluation of recorded repetitions (design section 9), as a session result.

Each repetition gets TTR = Σ‖q̇‖ / Σ‖q̇_d‖ with q_d the exercise's trajectory from the repetition's
first sample, F̄ = mean |F|, the fuzzy recommendation ε and the next target amplitude. The target
is what the file says (:mod:`~rehab_dashboard.library.recorded_target`): each repetition's
amplitude A_k read from its F_kd columns, the first repetition's being the nominal; a log without
them ran, as assumed, at the amplitude recommended after the previous repetition, starting from
the stated ``exercise.amplitude``. This is the one evaluation of a recording: the command line,
the Python API, the dashboard and the reports all call :func:`evaluate_recording`.
"""

from __future__ import annotations

import math

import numpy as np

from rehab_dashboard.core.adaptation import TargetAdapter
from rehab_dashboard.core.config import Config
from rehab_dashboard.core.dynamics import robot_array
from rehab_dashboard.core.metrics import measure_trial
from rehab_dashboard.core.reference import desired_trajectory, target_trajectory
from rehab_dashboard.core.simulation import (
    ControllerRun,
    Iteration,
    IterationMetrics,
    SessionResult,
    Trace,
)
from rehab_dashboard.core.smoothness import hand_smoothness
from rehab_dashboard.library.recorded_target import recorded_target
from rehab_dashboard.library.recording import Recording

__all__ = ["RECORDED", "evaluate_recording", "next_amplitude", "next_target"]

RECORDED = "recorded"
"""The name of a recording's run in its :class:`SessionResult`."""


def evaluate_recording(recording: Recording, cfg: Config) -> SessionResult:
    """The recovery evaluation of every repetition of ``recording``, as a session with one run,
    ``recorded``, under the config ``cfg``.

    Uses ``cfg.fuzzy`` (rules, scales, limits) whether or not ``fuzzy.enabled`` is set, the
    file's F_kd for the target where it has them, else ``cfg.exercise`` (the stated target).
    """
    target = recorded_target(recording, cfg)
    adapter = TargetAdapter(cfg.fuzzy, target.nominal)
    robot = robot_array(cfg.robot)
    constant = target.profile == "constant"
    iterations = []
    for i, rep in enumerate(recording.repetitions):
        n = rep.t.size
        qd, qd_dot, _ = desired_trajectory(rep.t)
        if target.amplitudes is not None and rep.Fkd is not None:
            adapter.amplitude = target.amplitudes[i]  # the amplitude it ran at
            fkd = rep.Fkd
        else:
            fkd = target_trajectory(rep.t, target.profile, adapter.amplitude)
        amplitude = adapter.amplitude
        tau = np.full((n, 2), np.nan)
        m = measure_trial(
            rep.t, rep.q, rep.qdot, qd, qd_dot, rep.F, fkd, tau, constant_target=constant
        )
        step = adapter.update(m.ttr, m.mean_force)
        measures = vars(m) | {
            "peak_torque": math.nan,
            "torque_rms": math.nan,
            "chatter": math.nan,
            "saturation": math.nan,
        }
        metrics = IterationMetrics(
            k=rep.k,
            **measures,
            epsilon=step.epsilon,
            target_amplitude=amplitude,
            energy=math.nan,
            recovery=None,
            spasm=None,  # a log does not say
            x_t=step.x_t,
            x_f=step.x_f,
            delta_epsilon=step.delta_epsilon,
            learning_frozen=None,
            torque_limit_exceeded=None,
            **vars(hand_smoothness(rep.t, rep.q, rep.qdot, qd, robot)),
        )
        trace = Trace(
            t=rep.t,
            q=rep.q,
            qdot=rep.qdot,
            qd=qd,
            qd_dot=qd_dot,
            F=rep.F,
            Fkd=fkd,
            tau=tau,
            w=np.full((n, 2), np.nan),
            wdot=np.full((n, 2), np.nan),
            sigma=np.full(n, np.nan),
            saturated=np.full((n, 2), np.nan),
        )
        iterations.append(Iteration(k=rep.k, trace=trace, metrics=metrics))
    run = ControllerRun(RECORDED, tuple(iterations), None, None)
    return SessionResult(config=cfg, runs={RECORDED: run}, elapsed_s=None)


def next_amplitude(m: IterationMetrics) -> float:
    """A_{k+1} = (1 + ε_k) A_k [N·m], the target recommended after the iteration whose measures
    are ``m`` (iteration ``m.k``).

    Design section 9 (ε is the change applied after the amplitude limits).
    """
    return m.target_amplitude * (1.0 + m.epsilon)


def next_target(result: SessionResult) -> float:
    """The amplitude recommended for the repetition after the last one of ``result`` (the
    evaluation of a recording) [N·m]."""
    return next_amplitude(result.runs[RECORDED].iterations[-1].metrics)
