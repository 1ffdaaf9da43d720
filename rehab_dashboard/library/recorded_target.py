"""The target a recording ran at: read from its own F_kd columns, or stated by the user.

A recording is judged by what the file says. When the log has ``Fkd1``/``Fkd2``, each
repetition's target amplitude A_k is read from them (design section 3: F_kd = A_k·p(t), p = 1 or
sin 2πt): the median of F_kd for a constant target, the least-squares amplitude of sin 2πt for a
sinusoidal one, and the largest |F_kd| for any other shape. The nominal A_0, which bounds the
fuzzy adapter's steps (design section 9: [0.5, 1.5]·A_0), is the first repetition's amplitude:
the first repetition runs at the nominal target (ε_1 = 0).

A log without them needs a target stated by the user (an option of ``import``, a field of the
dashboard, an argument of the Python API): the profile and the nominal amplitude, which the
evaluation then adapts repetition by repetition as the rules recommend. There is no silent
default: :class:`MissingTarget` says what to state. :meth:`RecordedTarget.describe` is the one
sentence every place prints to say where the target came from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.config.groups import DEFAULT_RULES
from rehab_dashboard.core.reference import target_profile
from rehab_dashboard.library.csv_format import CSVImportError
from rehab_dashboard.library.recording import Recording

__all__ = [
    "PROFILE_TOLERANCE",
    "MissingTarget",
    "RecordedTarget",
    "describe_rules",
    "has_target_columns",
    "recorded_target",
    "repetition_amplitude",
    "with_stated_target",
]

PROFILE_TOLERANCE = 0.01
"""F_kd follows a profile when it departs from A·p(t) by at most this fraction of max |F_kd|."""

_FLOOR = 1e-9


class MissingTarget(CSVImportError):
    """A log without F_kd columns and no target stated: the message says what to state."""


@dataclass(frozen=True)
class RecordedTarget:
    """Where a recording's target comes from, and what it is."""

    profile: str
    """``constant``, ``sinusoidal``, or ``recorded`` (F_kd of another shape)."""
    nominal: float
    """A_0 [N·m]: the first repetition's amplitude, or the stated one."""
    amplitudes: tuple[float, ...] | None
    """A_k of every repetition [N·m] read from the file; None when the target was stated."""

    @property
    def from_file(self) -> bool:
        """Whether the target was read from the file's F_kd columns."""
        return self.amplitudes is not None

    def describe(self) -> str:
        """One sentence: what the target is and where it was taken from."""
        if self.amplitudes is None:
            return (
                f"target stated for this log (it has no Fkd1/Fkd2 columns): {self.profile}, "
                f"{self.nominal:.3f} N·m at the first repetition, then as the rules recommend"
            )
        lo, hi = min(self.amplitudes), max(self.amplitudes)
        span = f"{lo:.3f} N·m" if hi - lo < 5e-4 else f"{lo:.3f}–{hi:.3f} N·m"
        shape = "neither constant nor sinusoidal" if self.profile == "recorded" else self.profile
        return (
            f"target from the file's Fkd1/Fkd2 columns: {shape}, {span} "
            f"(nominal {self.nominal:.3f} N·m, the first repetition's)"
        )


def has_target_columns(recording: Recording) -> bool:
    """Whether every repetition of ``recording`` has its F_kd (the file had the columns)."""
    return all(rep.Fkd is not None for rep in recording.repetitions)


def repetition_amplitude(t: np.ndarray, fkd: np.ndarray, profile: str) -> float:
    """A_k of one repetition's F_kd ``fkd`` ``(n, 2)`` [N·m] for a ``profile`` (design section 3).

    ``constant``: the median of F_kd; ``sinusoidal``: the least-squares A of A·sin 2πt, ``t``
    [s] from the repetition's first sample; ``recorded``: the largest |F_kd|.
    """
    if profile == "constant":
        return float(np.median(fkd))
    if profile == "sinusoidal":
        p, _ = target_profile(t, "sinusoidal")
        return float(np.sum(fkd * p[:, None]) / (2.0 * np.sum(p * p)))
    return float(np.max(np.abs(fkd)))


def _follows(t: np.ndarray, fkd: np.ndarray, profile: str) -> bool:
    amplitude = repetition_amplitude(t, fkd, profile)
    p, _ = target_profile(t, profile)
    scale = max(float(np.max(np.abs(fkd))), _FLOOR)
    return amplitude > 0 and float(np.max(np.abs(fkd - amplitude * p[:, None]))) <= (
        PROFILE_TOLERANCE * scale
    )


def recorded_target(recording: Recording, cfg: Config) -> RecordedTarget:
    """The target of ``recording``: from its F_kd columns, else the ``exercise`` group of ``cfg``
    (the stated one).

    Refuses (:class:`~rehab_dashboard.library.csv_format.CSVImportError`) a repetition whose
    F_kd is 0 throughout: no amplitude to rescale.
    """
    reps = recording.repetitions
    if not has_target_columns(recording):
        return RecordedTarget(cfg.exercise.target, float(cfg.exercise.amplitude), None)
    fkds = [(rep.t, rep.Fkd) for rep in reps if rep.Fkd is not None]
    profile = next(
        (p for p in ("constant", "sinusoidal") if all(_follows(t, f, p) for t, f in fkds)),
        "recorded",
    )
    amplitudes = tuple(repetition_amplitude(t, f, profile) for t, f in fkds)
    for rep, a in zip(reps, amplitudes, strict=True):
        if not a > _FLOOR:
            raise CSVImportError(
                f"{recording.source}: line {rep.first_row}: Fkd1/Fkd2 of repetition {rep.k} give "
                f"a target amplitude of {a:g} N·m; allowed: a positive target"
            )
    return RecordedTarget(profile, amplitudes[0], amplitudes)


def with_stated_target(
    recording: Recording, cfg: Config, target: tuple[str, float] | None
) -> Config:
    """``cfg`` with the target of ``recording`` in ``exercise.target`` and ``exercise.amplitude``.

    From the file's F_kd when it has them (``target`` is then not used; a target of another
    shape keeps the config's profile); else ``target`` = (profile, nominal amplitude [N·m]),
    the one the user stated. Without either, :class:`MissingTarget`.
    """
    if has_target_columns(recording):
        found = recorded_target(recording, cfg)
        keys: dict[str, object] = {"exercise.amplitude": found.nominal}
        if found.profile != "recorded":
            keys["exercise.target"] = found.profile
        try:
            return cfg.with_overrides(keys)
        except ConfigError:  # beyond the config's range: the evaluation reads the file anyway
            return cfg
    if target is None:
        raise MissingTarget(
            f"{recording.source}: no Fkd1/Fkd2 columns, so the target it ran at is not known; "
            "state it: its profile (constant or sinusoidal) and amplitude [N·m]"
        )
    profile, amplitude = target
    return cfg.with_overrides({"exercise.target": profile, "exercise.amplitude": amplitude})


def describe_rules(cfg: Config) -> str:
    """Which fuzzy rules of ``cfg`` judged the recording: the default table, or an edited one."""
    fis = f" (read from {cfg.fuzzy.fis})" if cfg.fuzzy.fis else ""
    if tuple(cfg.fuzzy.rules) == tuple(DEFAULT_RULES):
        return f"the default rule table{fis}"
    return f"an edited rule table{fis}"
