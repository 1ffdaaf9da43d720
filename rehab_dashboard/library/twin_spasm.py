"""Where a repetition's stiffness burst (a spasm, design section 4) was, and how strong.

A repetition stands out when its own fit's stiffness exceeds the others' median by
:data:`BURST_SIGMAS` standard errors and by a fifth, or when its residual is over three times
theirs (a burst inside one repetition can also drive its fit astray). Inside it, the local
stiffness at each sample, with the other parameters interpolated from the repetitions that do
not stand out, finds the burst: its peak and where it stood above half its rise. The spasm of
the model, K·(1 + (gain − 1)·w(t)) with w a raised cosine over [t_s, t_s + d], is then fitted
to that repetition: its gain by least squares with the other parameters, t_s and d the best of
a small grid around the burst. A burst weaker than :data:`MIN_GAIN` is not one.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rehab_dashboard.core.limb import spasm_weights
from rehab_dashboard.library.twin_model import RepData, model_torque
from rehab_dashboard.library.twin_solve import FitStats, solve
from rehab_dashboard.library.twin_words import no_spasm

__all__ = ["BURST_SIGMAS", "MIN_GAIN", "Burst", "find_bursts", "with_spasm"]

BURST_SIGMAS = 3.0
"""How far a repetition's stiffness must stand above the others' median, in standard errors."""
MIN_GAIN = 1.2
"""The least peak stiffness over the others' that counts as a burst."""


@dataclass(frozen=True)
class Burst:
    """A stiffness burst in one repetition: where, how strong, and the fit that models it."""

    k: int
    """The repetition."""
    start: float
    """t_s of the fitted spasm window [s, from the repetition's start]."""
    duration: float
    """d of the fitted spasm window [s]."""
    gain: float
    """The fitted spasm gain: the stiffness at the burst's height over its level [1]."""
    gain_se: float
    """Its standard error."""
    level: float
    """The stiffness outside the burst [N·m/rad]."""
    stats: FitStats
    """The repetition's fit with the spasm in the model."""

    def describe(self) -> str:
        """One sentence: where the burst was and how strong."""
        return (
            f"stiffness burst in repetition {self.k} from {self.start:.2f} s to "
            f"{self.start + self.duration:.2f} s (strongest at {self.start + self.duration / 2:.2f}"
            f" s): {self.gain:.2f} ± {1.96 * self.gain_se:.2f}× the stiffness "
            f"({self.level:.3g} → {self.gain * self.level:.3g} N·m/rad), a spasm"
        )


def _reference(fits: Sequence[FitStats], calm: list[int], i: int) -> np.ndarray:
    """Each parameter at repetition index ``i``, interpolated from the calm repetitions."""
    xs = np.array([fits[c].x for c in calm])
    return np.array([np.interp(i, calm, xs[:, j]) for j in range(xs.shape[1])])


def _local_stiffness(rep: RepData, keys: Sequence[str], x: np.ndarray) -> np.ndarray:
    """K at each sample from a 3-sample window, the other parameters held at ``x``."""
    values = dict(zip(keys, x, strict=True))
    r = no_spasm(rep)
    unit = values | {"stiffness": 1.0, "damping": 0.0, "effort": 0.0}
    rest = values | {"stiffness": 0.0}
    a = model_torque(r, list(unit), list(unit.values()))
    b = rep.F - model_torque(r, list(rest), list(rest.values()))
    num = np.convolve(np.sum(a * b, axis=1), np.ones(3), mode="same")
    den = np.convolve(np.sum(a * a, axis=1), np.ones(3), mode="same")
    return np.where(den > 1e-12, num / np.where(den > 1e-12, den, 1.0), 0.0)


def with_spasm(rep: RepData, start: float, duration: float) -> RepData:
    """``rep`` with a spasm window from ``start`` lasting ``duration`` [s] in its limb."""
    limb = rep.limb._replace(spasm=True, spasm_start=start, spasm_duration=duration)
    return replace(rep, limb=limb, spasm=spasm_weights(rep.t, start, duration))


def _cost(stats: FitStats) -> float:
    return sum(v * v for v in stats.rms)


def find_bursts(
    fits: Sequence[FitStats], reps: Sequence[RepData], keys: Sequence[str], sigma: np.ndarray
) -> list[Burst]:
    """The stiffness bursts of a per-repetition fit: ``fits`` of each of ``reps`` alone, of the
    ``keys``, weighted by the whole fit's residual ``sigma`` per joint [N·m] (see the module
    docstring)."""
    if "stiffness" not in keys or len(fits) < 3:
        return []
    j = list(keys).index("stiffness")
    v = np.array([f.x[j] for f in fits])
    se = np.array([f.estimates[j].se for f in fits])
    rms = np.array([_cost(f) for f in fits])
    suspect = []
    for i in range(len(fits)):
        others = np.delete(v, i)
        level = float(np.median(others))
        spread = 1.4826 * float(np.median(np.abs(others - level)))
        high = v[i] - level > BURST_SIGMAS * math.hypot(se[i], spread) and v[i] > 1.2 * level
        if high or rms[i] > 9.0 * float(np.median(np.delete(rms, i))):
            suspect.append(i)
    calm = [i for i in range(len(fits)) if i not in suspect]
    if len(calm) < 2:
        return []
    out = []
    for i in suspect:
        ref = _reference(fits, calm, i)
        level = float(ref[j])
        local = _local_stiffness(reps[i], keys, ref)
        top = int(np.argmax(local))
        if level <= 0 or local[top] < MIN_GAIN * level:
            continue
        half = level + 0.5 * (local[top] - level)
        lo = hi = top
        while lo > 0 and local[lo - 1] >= half:
            lo -= 1
        while hi < local.size - 1 and local[hi + 1] >= half:
            hi += 1
        t = reps[i].t
        step = float(np.median(np.diff(t)))
        centre, width = 0.5 * (t[lo] + t[hi]), max(float(t[hi] - t[lo]) + step, 2 * step)
        best: tuple[float, float, float, FitStats] | None = None
        for d in (1.4 * width, 1.7 * width, 2.0 * width, 2.4 * width, 2.8 * width):
            for c in centre + step * np.array([-1.0, -0.5, 0.0, 0.5, 1.0]):
                start = max(0.0, float(c - d / 2))
                rep = with_spasm(reps[i], start, float(d))
                x0 = np.append(ref, local[top] / level)
                stats = solve([rep], [*keys, "spasm_gain"], x0, sigma=sigma)
                if best is None or _cost(stats) < best[2]:
                    best = (start, float(d), _cost(stats), stats)
        if best is None:
            continue
        start, d, _, stats = best
        gain = stats.estimates[-1]
        out.append(Burst(k=reps[i].k, start=start, duration=d, gain=gain.value,
                         gain_se=gain.se, level=float(stats.x[j]), stats=stats))  # fmt: skip
    return [b for b in out if b.gain >= MIN_GAIN]
