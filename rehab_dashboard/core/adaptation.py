"""The fuzzy adaptation of the target between iterations (paper section 2.1, design section 9).

After iteration k the recovery evaluator reads the change of the patient's trajectory tracking
ratio and of the mean interaction torque,

    ΔTTR = TTR_k − TTR_{k−1},   ΔF̄_rel = (F̄'_k − F̄'_{k−1}) / F̄'_{k−1},   F̄' = F̄ / A_k

(F̄' normalised by the target amplitude so the adapter does not react to its own last step; the
paper's raw F̄ is an option), normalises them, x_T = clip(ΔTTR/0.05, ±1), x_F = clip(ΔF̄_rel/0.2,
±1), and the fuzzy rules give Δε. Then ε_k = clip(Δε, ±0.5) (not accumulated) and

    A_{k+1} = (1 + ε_k) A_k,  kept within [0.5, 1.5] × A_0,

the ε reported being the one applied after that limit. ε_1 = 0: there is no previous iteration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from rehab_dashboard.core.config import FuzzyParams

__all__ = ["AdaptationStep", "TargetAdapter", "normalised_force", "recovery_inputs"]


def normalised_force(p: FuzzyParams, mean_force: float, amplitude: float) -> float:
    """F̄' = F̄ / A_k, ``mean_force`` F̄ over ``amplitude`` A_k (or the paper's raw F̄ when
    ``fuzzy.force_normalised`` of ``p`` is off).

    Design section 9; ``mean_force``, ``amplitude`` [N·m].
    """
    return mean_force / amplitude if p.force_normalised else mean_force


def recovery_inputs(
    p: FuzzyParams, prev: tuple[float, float], ttr: float, force: float
) -> tuple[float, float, float]:
    """(x_T, x_F, Δε) after an iteration with ``ttr`` and F̄' ``force``, the one before ``prev``.

    ΔTTR = TTR_k − TTR_{k−1} and ΔF̄_rel = (F̄'_k − F̄'_{k−1}) / F̄'_{k−1} (0 when F̄'_{k−1} is 0),
    normalised by ``fuzzy.ttr_scale`` and ``fuzzy.force_scale``; Δε from the rules (or from
    ``fuzzy.system``, whose inputs are clipped to its own ranges; Δε is then clamped to ±0.5 by
    :class:`TargetAdapter` as always). ``p`` is the fuzzy group (scales, rules, terms, system),
    ``prev`` = (TTR_{k−1}, F̄'_{k−1}), ``ttr`` in [0, 1].

    Design section 9.
    """
    from rehab_dashboard.core.recovery import (  # skfuzzy loads only when needed
        evaluate_params,
        normalise_inputs,
    )

    prev_ttr, prev_force = prev
    d_ttr = ttr - prev_ttr
    d_force = (force - prev_force) / prev_force if prev_force > 1e-12 else 0.0
    x_t, x_f = normalise_inputs(d_ttr, d_force, p.ttr_scale, p.force_scale)
    return float(x_t), float(x_f), float(evaluate_params(p, x_t, x_f))


@dataclass(frozen=True)
class AdaptationStep:
    """What the adapter read and decided after one iteration."""

    x_t: float
    """Normalised ΔTTR fed to the rules (0 after the first iteration)."""
    x_f: float
    """Normalised relative ΔF̄ fed to the rules."""
    delta_epsilon: float
    """The rules' output Δε before any limit."""
    epsilon: float
    """The change of the target applied: A_{k+1} / A_k − 1, after the amplitude limits."""
    next_amplitude: float
    """A_{k+1} [N·m]."""


@dataclass
class TargetAdapter:
    """The state of the fuzzy adaptation across a session's iterations."""

    params: FuzzyParams
    """The fuzzy group: the rules, their terms, the input scales and the amplitude limits."""
    nominal: float
    """The therapist's nominal amplitude A_0 [N·m]."""
    amplitude: float = field(init=False)
    """The target amplitude of the coming iteration [N·m]."""
    _prev: tuple[float, float] | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self.amplitude = self.nominal

    def update(self, ttr: float, mean_force: float) -> AdaptationStep:
        """Read iteration k's ``ttr`` (TTR, in [0, 1]) and ``mean_force`` (F̄ [N·m], measured with
        the current amplitude) and step."""
        p = self.params
        current = normalised_force(p, mean_force, self.amplitude)
        if self._prev is None:
            x_t = x_f = delta = 0.0
        else:
            x_t, x_f, delta = recovery_inputs(p, self._prev, ttr, current)
        self._prev = (ttr, current)
        eps = min(0.5, max(-0.5, delta)) if math.isfinite(delta) else 0.0
        lo, hi = p.min_scale * self.nominal, p.max_scale * self.nominal
        nxt = min(hi, max(lo, (1.0 + eps) * self.amplitude))
        step = AdaptationStep(
            x_t=float(x_t),
            x_f=float(x_f),
            delta_epsilon=float(delta),
            epsilon=nxt / self.amplitude - 1.0,
            next_amplitude=nxt,
        )
        self.amplitude = nxt
        return step
