"""What a fit cannot tell, in plain words, and where a stiffness burst (a spasm) was.

:func:`judge` reads a fit's statistics and says, for each parameter the recording cannot tell,
why: it has no effect here (the Jacobian has no rank for it), it ran to the end of its allowed
range, its interval is wider than the value itself, or the sensors' noise in q and q̇ pulls it
by more than half a standard error (the interval does not allow for that) and a ten-thousandth of
its value. Parameters that trade
off closely are named too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from rehab_dashboard.library.recorded_target import RecordedTarget
from rehab_dashboard.library.twin_model import BLOCK_S, RepData, model_torque
from rehab_dashboard.library.twin_solve import FitStats

__all__ = ["deflection", "judge", "label", "no_spasm"]

_FLOOR = {"stiffness": 1.0, "damping": 0.05, "rom": 0.05, "effort": 0.05, "rest1": 0.05,
          "rest2": 0.05, "spasm_gain": 0.1}  # fmt: skip
_NAMES = {"stiffness": "stiffness", "damping": "damping", "rom": "range of motion",
          "effort": "effort", "rest1": "rest posture of joint 1",
          "rest2": "rest posture of joint 2", "spasm_gain": "spasm gain"}  # fmt: skip


def label(key: str) -> str:
    """The plain name of ``limb.<key>`` (``range of motion`` for the ``key`` ``rom``)."""
    return _NAMES[key.removeprefix("limb.")]


def _num(x: float) -> str:
    return f"{x:.4g}"


def deflection(reps: Sequence[RepData], stats: FitStats) -> float:
    """RMS of q_h − q over ``reps`` at the estimate ``stats`` [rad]: how far the robot held the
    limb off its own path."""
    keys, x = list(stats.keys), list(stats.x)
    unit = dict(zip(keys, x, strict=True)) | {"stiffness": 1.0, "damping": 0.0, "effort": 0.0}
    ks, xs = list(unit), list(unit.values())
    sq, n = 0.0, 0
    for r in reps:
        f = model_torque(no_spasm(r), ks, xs)
        sq += float(np.sum(f**2))
        n += f.size
    return math.sqrt(sq / n) if n else 0.0


def no_spasm(r: RepData) -> RepData:
    """``r`` with its limb's spasm switched off."""
    return replace(r, limb=r.limb._replace(spasm=False))


def judge(
    stats: FitStats, reps: Sequence[RepData], target: RecordedTarget
) -> tuple[list[str], tuple[str, ...]]:
    """The warnings of the fit ``stats`` of ``reps`` with the ``target``, and the keys it can
    tell (identifiable)."""
    words: list[str] = []
    told = []
    values = dict(zip(stats.keys, stats.x, strict=True))
    rom = values.get("rom", reps[0].limb.rom)
    dev = deflection(reps, stats)
    noise_q = max(float(np.max(r.noise_q)) for r in reps)
    constant = target.profile == "constant"
    for j, (k, e) in enumerate(zip(stats.keys, stats.estimates, strict=True)):
        name, unit = label(k), f" {e.unit}" if e.unit != "1" else ""
        why = ""
        if (
            k in ("effort", "rest1", "rest2")
            and constant
            and ({"effort", "rest1", "rest2"} & (set(stats.keys) - {k}))
        ):
            why = (
                f"the target never changes ({target.nominal:.3g} N·m), so the patient's own push "
                "(effort) and the rest posture both add a constant torque; fit one of them"
            )
        elif k in ("rest1", "rest2") and abs(1.0 - rom) < 0.05:
            why = f"with the range of motion at {rom:.2f} the limb's path hardly depends on it"
        elif min(stats.r2) < 0.9:
            why = (
                f"no one value fits the whole recording (R² {stats.r2[0]:.2f} and "
                f"{stats.r2[1]:.2f})"
            )
        elif k in ("stiffness", "damping") and dev < 20 * max(noise_q, 1e-4):
            why = (
                f"the arm stayed within {dev:.2g} rad (RMS) of the path the patient can make, so "
                "the robot hardly deflected the limb"
            )
        half = e.high - e.value
        if k in stats.null or not math.isfinite(e.se):
            words.append(
                f"{name} cannot be told from this recording: "
                f"{why or 'it does not change the torque this recording shows'}"
            )
        elif e.at_bound:
            words.append(
                f"{name} ran to the end of its allowed range ({_num(e.value)}{unit}): the "
                "recording asks for a value the model does not allow, so its interval says nothing"
            )
        elif half > 0.5 * max(abs(e.value), _FLOOR[k]):
            words.append(
                f"{name} cannot be told from this recording: its 95 % interval, {_num(e.low)} to "
                f"{_num(e.high)}{unit}, is wider than the value itself"
                + (f"; {why}" if why else "")
            )
        elif abs(stats.noise_bias[j]) > max(0.5 * e.se, 1e-4 * max(abs(e.value), _FLOOR[k])):
            words.append(
                f"{name} may be off by about {_num(-stats.noise_bias[j])}{unit} "
                f"({abs(stats.noise_bias[j]) / e.se:.1f} standard errors, which its interval "
                f"does not allow for): the encoders' noise ({noise_q:.2g} rad in the fit's "
                f"{BLOCK_S:g} s means) is not small beside how far the robot deflected the limb "
                f"({dev:.2g} rad RMS)"
            )
        else:
            told.append(k)
    corr = stats.correlation
    for a in range(len(told)):
        for b in range(a + 1, len(told)):
            ia, ib = stats.keys.index(told[a]), stats.keys.index(told[b])
            c = corr[ia, ib]
            if math.isfinite(c) and abs(c) > 0.95:
                words.append(
                    f"{label(told[a])} and {label(told[b])} trade off (correlation {c:+.2f}): "
                    "this recording tells their combination better than either"
                )
    return words, tuple(told)
