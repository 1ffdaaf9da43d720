"""A patient twin: the limb model of design section 4 fitted to a recording.

    F = K(q_h − q) + B(q̇_h − q̇) + e·F_0d,   q_h = q_c + rom·(q_d − q_c)

Given a recording's q, q̇ and F and the exercise (q_d, and the target F_0d the file says, see
:mod:`~rehab_dashboard.library.recorded_target`), :func:`fit_twin` estimates any subset of the
limb's stiffness K, damping B, range of motion rom, effort e and rest posture q_c by least squares
(:mod:`~rehab_dashboard.library.twin_model`); the others come from the config. It reports each
estimate with its standard error and 95 % interval, their correlations, what the recording cannot
tell in plain words (:mod:`~rehab_dashboard.library.twin_words`), the RMS residual and R² per
joint, and, per repetition, the estimates again and any stiffness burst (a spasm). The twin is a
session file: the config with the estimates in it, which ``simulate --config`` replays and a
cohort can vary around. A recording no limb can be fitted to is refused
(:mod:`~rehab_dashboard.library.twin_checks`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rehab_dashboard.core.config import Config
from rehab_dashboard.library.recorded_target import (
    RecordedTarget,
    recorded_target,
    with_stated_target,
)
from rehab_dashboard.library.recording import Recording
from rehab_dashboard.library.session import SavedSession, now_iso
from rehab_dashboard.library.twin_checks import TwinError, check_for_fit
from rehab_dashboard.library.twin_model import FIELDS, FIT_KEYS, model_torque, prepare
from rehab_dashboard.library.twin_solve import FitStats, solve
from rehab_dashboard.library.twin_spasm import Burst, find_bursts, with_spasm
from rehab_dashboard.library.twin_words import judge

__all__ = [
    "DEFAULT_FIT",
    "SCHEDULE_TOLERANCE",
    "TwinFit",
    "TwinRepetition",
    "fit_twin",
    "parse_fit_keys",
]

DEFAULT_FIT = ("stiffness", "damping", "rom", "effort")
"""What ``fit`` estimates unless told (the rest posture needs rom < 1 and a changing target)."""


def parse_fit_keys(text: str | Sequence[str] | None) -> tuple[str, ...]:
    """The keys of ``text``: ``"stiffness,rom"``, ``["limb.damping"]``, ``"rest"`` (both joints)
    or ``"all"`` (None: :data:`DEFAULT_FIT`).

    Refuses an unknown name in one line (:class:`TwinError`).
    """
    if text is None:
        return DEFAULT_FIT
    items = text.split(",") if isinstance(text, str) else list(text)
    wanted: set[str] = set()
    for raw in items:
        item = raw.strip().removeprefix("limb.")
        if item == "all":
            wanted.update(FIT_KEYS)
        elif item == "rest":
            wanted.update(("rest1", "rest2"))
        elif item in FIT_KEYS:
            wanted.add(item)
        elif item:
            raise TwinError(
                f"--fit: {raw.strip()!r} is not a limb parameter; allowed: "
                f"{', '.join(FIT_KEYS)}, rest (both joints) or all"
            )
    if not wanted:
        raise TwinError("--fit: no parameter named; allowed: " + ", ".join(FIT_KEYS))
    return tuple(k for k in FIT_KEYS if k in wanted)


@dataclass(frozen=True)
class TwinRepetition:
    """The estimates from one repetition alone."""

    k: int
    """The repetition's number in the recording."""
    stats: FitStats
    """The fit of this repetition alone."""
    warnings: tuple[str, ...]
    """What to mistrust in it, in plain words."""


@dataclass(frozen=True)
class TwinFit:
    """A twin fitted to a recording (see the module docstring)."""

    source: str
    """The recording's file name."""
    keys: tuple[str, ...]
    """The limb's keys estimated, without ``limb.`` (``stiffness``, ``rom``)."""
    target: RecordedTarget
    """The recording's target (from its F_kd, or as stated)."""
    stats: FitStats
    """The fit of the whole recording."""
    warnings: tuple[str, ...]
    """What to mistrust in the fit, in plain words."""
    identifiable: tuple[str, ...]
    """The keys this recording can tell (no warning about them)."""
    repetitions: tuple[TwinRepetition, ...]
    """Per repetition (``per_repetition``), else empty."""
    bursts: tuple[Burst, ...]
    """The stiffness bursts (spasms) found fitting per repetition, else empty."""
    config: Config
    """The twin: the config with the estimates (and what the file says) in it."""
    notes: tuple[str, ...]
    """What the twin took from where."""
    model: tuple[np.ndarray, ...]
    """The twin's F ``(n, 2)`` [N·m] at every recorded sample of each repetition: of each
    repetition's own fit when fitted per repetition, else of the whole recording's."""
    seconds: float
    """The fit's time [s]."""

    def estimate(self, key: str) -> Any:
        """The :class:`~rehab_dashboard.library.twin_model.Estimate` of ``limb.<key>`` (``key``
        with or without ``limb.``)."""
        name = key.removeprefix("limb.")
        return self.stats.estimates[self.keys.index(name)]

    def session(self, name: str | None = None) -> SavedSession:
        """The twin as a session file named ``name`` (None: ``twin of <file>``; ``simulate
        --config`` and ``cohort`` read it)."""
        lines = [f"twin fitted to {self.source}:"]
        for e in self.stats.estimates:
            unit = "" if e.unit == "1" else f" {e.unit}"
            lines.append(f"{e.key} = {e.value:.4g} ± {e.se:.2g}{unit}")
        lines += self.warnings
        return SavedSession(
            name=name or f"twin of {Path(self.source).stem}"[:120],
            config=self.config,
            note="\n".join(lines),
            created=now_iso(),
        )

    def to_dict(self) -> dict[str, Any]:
        """The fit as plain JSON-ready values (intervals, correlations, goodness, bursts)."""

        def est(stats: FitStats) -> list[dict[str, Any]]:
            return [
                {"key": e.key, "value": e.value, "se": _finite(e.se), "low": _finite(e.low),
                 "high": _finite(e.high), "unit": e.unit, "at_bound": e.at_bound}
                for e in stats.estimates
            ]  # fmt: skip

        s = self.stats
        return {
            "source": self.source,
            "fit": list(self.keys),
            "target": self.target.describe(),
            "estimates": est(s),
            "correlation": [[_finite(c) for c in row] for row in s.correlation.tolist()],
            "joints": [{"joint": j + 1, "rms": s.rms[j], "r2": _finite(s.r2[j])} for j in range(2)],
            "samples": s.samples,
            "identifiable": [f"limb.{k}" for k in self.identifiable],
            "warnings": list(self.warnings),
            "repetitions": [
                {
                    "k": r.k,
                    "estimates": est(r.stats),
                    "rms": list(r.stats.rms),
                    "warnings": list(r.warnings),
                }
                for r in self.repetitions
            ],
            "bursts": [vars(b) | {"text": b.describe()} for b in self.bursts],
            "notes": list(self.notes),
            "seconds": self.seconds,
        }


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _twin_config(
    cfg: Config, recording: Recording, keys: Sequence[str], x: np.ndarray,
    target: RecordedTarget, bursts: Sequence[Burst],
    schedule: tuple[np.ndarray, float, float] | None,
) -> tuple[Config, list[str]]:  # fmt: skip
    notes = [target.describe()]
    keys_set: dict[str, Any] = {f"limb.{k}": float(v) for k, v in zip(keys, x, strict=True)}
    if schedule is not None:
        _, r0, r1 = schedule
        keys_set |= {"limb.recovery": r0, "limb.recovery_end": r1}
        notes.append(
            f"the repetitions' range of motion and effort follow a recovery level from {r0:.3f} "
            f"to {r1:.3f} (rom = 0.4 + 0.6 r, e = r): the twin has that schedule, and the other "
            "parameters' median over the repetitions"
        )
    elif ({"rom", "effort"} & set(keys)) and cfg.limb.recovery is not None:
        keys_set |= {"limb.recovery": None, "limb.recovery_end": None}
        notes.append("the config's recovery level is cleared: rom and effort are set directly")
    keys_set["session.iterations"] = len(recording.repetitions)
    adapted = (
        target.amplitudes is not None and max(target.amplitudes) - min(target.amplitudes) > 1e-3
    )
    if target.amplitudes is not None:
        keys_set["fuzzy.enabled"] = adapted
        notes.append(
            "the file's target changed between repetitions: the twin adapts it (fuzzy on)"
            if adapted
            else "the file's target stayed: the twin keeps it (fuzzy off)"
        )
    first = np.array(
        [[r.q[0, 0], r.qdot[0, 0], r.q[0, 1], r.qdot[0, 1]] for r in recording.repetitions]
    )
    s0 = tuple(float(round(v, 3)) for v in first.mean(axis=0))
    keys_set["exercise.initial_state"] = s0
    notes.append(f"S(0) = [{', '.join(f'{v:g}' for v in s0)}]: the repetitions' mean first sample")
    if bursts:
        b = max(bursts, key=lambda b: b.gain)
        start = min(b.start, 1.0)
        keys_set |= {
            "limb.spasm_iteration": b.k, "limb.spasm_start": start,
            "limb.spasm_duration": min(b.duration, 1.0 - start), "limb.spasm_gain": b.gain,
        }  # fmt: skip
        notes.append(f"the twin has the spasm of repetition {b.k} ({b.gain:.1f}×)")
    return cfg.with_overrides(keys_set), notes


def fit_twin(
    recording: Recording,
    cfg: Config,
    *,
    keys: Sequence[str] | str | None = None,
    per_repetition: bool = False,
    target: tuple[str, float] | None = None,
) -> TwinFit:
    """Fit the limb of design section 4 to ``recording`` (see the module docstring).

    ``keys``: what to estimate (:func:`parse_fit_keys`; default :data:`DEFAULT_FIT`); the rest
    of the limb, the robot and the controller come from ``cfg``. ``target`` = (profile,
    amplitude [N·m]) for a log without Fkd1/Fkd2 columns. ``per_repetition``: also fit each
    repetition alone, and look for stiffness bursts.
    """
    began = time.perf_counter()
    keys = parse_fit_keys(keys if keys is not None else None)
    check_for_fit(recording, keys)
    cfg = with_stated_target(recording, cfg, target)
    cfg = cfg.with_overrides({"session.iterations": len(recording.repetitions)})
    found = recorded_target(recording, cfg)
    reps = prepare(recording, cfg, found)
    x0 = np.array([getattr(reps[0].limb, _field(k)) for k in keys], dtype=np.float64)
    stats = solve(reps, keys, x0)
    warnings, told = judge(stats, reps, found)
    per: list[TwinRepetition] = []
    bursts: list[Burst] = []
    if per_repetition:
        sigma = np.array(stats.rms)
        for rep in reps:
            one = solve([rep], keys, stats.x, sigma=sigma)
            per.append(TwinRepetition(rep.k, one, tuple(judge(one, [rep], found)[0])))
        bursts = find_bursts([p.stats for p in per], reps, keys, sigma)
        for b in bursts:  # that repetition's estimates come from the fit with its spasm
            i = next(i for i, p in enumerate(per) if p.k == b.k)
            per[i] = TwinRepetition(b.k, b.stats, (b.describe(),))
    warnings += _misfit(reps, keys, stats, per_repetition, bursts=bool(bursts))
    x, schedule = stats.x, _schedule(per, keys, bursts)
    if schedule is not None:
        x = schedule[0]
    twin, notes = _twin_config(cfg, recording, keys, x, found, bursts, schedule)
    raw = prepare(recording, cfg, found, block_s=None)
    if per:  # each repetition's own fit, its spasm included
        model = []
        spasms = {b.k: b for b in bursts}
        for r, p in zip(raw, per, strict=True):
            burst = spasms.get(r.k)
            r = with_spasm(r, burst.start, burst.duration) if burst is not None else r
            model.append(model_torque(r, p.stats.keys, p.stats.x))
    else:
        model = [model_torque(r, keys, stats.x) for r in raw]
    return TwinFit(
        source=recording.source, keys=keys, target=found, stats=stats,
        warnings=tuple(warnings), identifiable=told, repetitions=tuple(per),
        bursts=tuple(bursts), config=twin, notes=tuple(notes), model=tuple(model),
        seconds=time.perf_counter() - began,
    )  # fmt: skip


SCHEDULE_TOLERANCE = 0.02
"""Per-repetition rom and effort follow a recovery schedule when neither departs from it by more
than this."""


def _schedule(
    per: Sequence[TwinRepetition], keys: Sequence[str], bursts: Sequence[Burst]
) -> tuple[np.ndarray, float, float] | None:
    """A recovery level r rising linearly over the repetitions that the per-repetition rom and
    effort follow (design section 4: rom = 0.4 + 0.6 r, e = r): the twin's parameters (the
    median of the others) and r at the first and last repetition; None when they do not."""
    if len(per) < 3 or not {"rom", "effort"} <= set(keys):
        return None
    ks = np.array([p.k for p in per], dtype=np.float64)
    rom = np.array([p.stats.x[list(keys).index("rom")] for p in per])
    effort = np.array([p.stats.x[list(keys).index("effort")] for p in per])
    slope, cut = np.polyfit(ks, effort, 1)
    line = cut + slope * ks
    if (
        np.max(np.abs(effort - line)) > SCHEDULE_TOLERANCE
        or np.max(np.abs(rom - (0.4 + 0.6 * line))) > SCHEDULE_TOLERANCE
    ):
        return None
    r0, r1 = float(line[0]), float(line[-1])
    if not (0.0 <= r0 <= 1.0 and 0.0 <= r1 <= 1.0) or abs(r1 - r0) < SCHEDULE_TOLERANCE:
        return None
    x = np.median(np.array([p.stats.x[: len(keys)] for p in per]), axis=0)
    return x, round(r0, 3), round(r1, 3)


def _field(key: str) -> str:
    return FIELDS[key]


def _misfit(
    reps: Sequence[Any], keys: Sequence[str], stats: FitStats, per_repetition: bool, *,
    bursts: bool,
) -> list[str]:  # fmt: skip
    """A repetition the whole fit misses by far more than the others, or a poor fit: say so."""
    words = []
    worst_r2 = min(stats.r2)
    if worst_r2 < 0.9:
        words.append(
            f"one set of parameters fits this recording poorly (R² {stats.r2[0]:.2f} and "
            f"{stats.r2[1]:.2f}): the limb changed during the session"
            + (
                "; the estimates per repetition show how"
                if per_repetition
                else "; --per-repetition shows how"
            )
        )
    rms = [float(np.sqrt(np.mean((model_torque(r, keys, stats.x) - r.F) ** 2))) for r in reps]
    level = float(np.median(rms))
    worst = int(np.argmax(rms))
    if len(reps) >= 3 and not bursts and level > 0 and rms[worst] > 3 * level:
        words.append(
            f"repetition {reps[worst].k} fits worse than the others (RMS residual "
            f"{rms[worst]:.3g} against {level:.3g} N·m): the limb changed during it, a spasm "
            "perhaps" + ("" if per_repetition else "; --per-repetition says where")
        )
    return words
