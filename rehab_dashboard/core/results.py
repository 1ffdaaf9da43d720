"""What a session returns: per-sample traces, per-iteration measures, runs and the session.

Every field carries its unit as dataclass metadata (``field(metadata={"unit": ...})``), read by
:func:`metric_unit` and :func:`trace_unit`; :data:`METRIC_UNITS` and :data:`TRACE_UNITS` are
read-only views built from that metadata, not lists kept beside it. The measures are those of
design section 10; :mod:`~rehab_dashboard.core.simulation` fills them.
"""

from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields
from types import MappingProxyType
from typing import Any, Generic, Protocol, TypeVar

import numpy as np

from rehab_dashboard.core.config import Config

__all__ = [
    "METRIC_KEYS",
    "METRIC_UNITS",
    "MIXED",
    "TRACE_UNITS",
    "ControllerRun",
    "Iteration",
    "IterationMetrics",
    "RunMeasures",
    "SessionMeasures",
    "SessionResult",
    "Trace",
    "metric_unit",
    "trace_unit",
]

MIXED = "mixed (eq. 3)"
"""The unit of w, ẇ, σ̂ and E_k: eq. 3 as printed adds rad, rad/s and N·m."""


def _unit(unit: str, default: Any = MISSING) -> Any:
    """A dataclass field carrying its unit as metadata (read by :func:`metric_unit`)."""
    return field(default=default, metadata={"unit": unit})


@dataclass(frozen=True)
class Trace:
    """The per-sample record of one iteration at the control samples t_n = n Δt."""

    t: np.ndarray = field(metadata={"unit": "s"})
    """Time within the iteration, ``(n,)`` [s]."""
    q: np.ndarray = field(metadata={"unit": "rad"})
    """Joint angles, ``(n, 2)`` [rad]."""
    qdot: np.ndarray = field(metadata={"unit": "rad/s"})
    """Joint speeds, ``(n, 2)`` [rad/s]."""
    qd: np.ndarray = field(metadata={"unit": "rad"})
    """Desired joint angles q_d, ``(n, 2)`` [rad]."""
    qd_dot: np.ndarray = field(metadata={"unit": "rad/s"})
    """Desired joint speeds, ``(n, 2)`` [rad/s]."""
    F: np.ndarray = field(metadata={"unit": "N·m"})
    """Measured interaction torque, ``(n, 2)`` [N·m]."""
    Fkd: np.ndarray = field(metadata={"unit": "N·m"})
    """Target interaction torque F_kd, ``(n, 2)`` [N·m]."""
    tau: np.ndarray = field(metadata={"unit": "N·m"})
    """Control torque τ, ``(n, 2)`` [N·m]."""
    w: np.ndarray = field(metadata={"unit": MIXED})
    """Impedance error w (eq. 14), ``(n, 2)`` [mixed: rad, rad/s and N·m added, eq. 3]."""
    wdot: np.ndarray = field(metadata={"unit": MIXED})
    """Its rate ẇ (eq. 15), ``(n, 2)`` [mixed]."""
    sigma: np.ndarray = field(metadata={"unit": MIXED})
    """σ̂_k used at each sample (eq. 6; 0 for the impedance controller), ``(n,)`` [mixed]."""
    saturated: np.ndarray = field(metadata={"unit": "1"})
    """1 where the joint's command was clipped at ``robot.torque_max``, else 0, ``(n, 2)``
    (NaN when unknown, as in a recording)."""

    def columns(self) -> dict[str, np.ndarray]:
        """One 1-D column per scalar signal, named with joint and unit (``F1 [N·m]``)."""
        out: dict[str, np.ndarray] = {}
        for f in fields(self):
            name, unit = f.name, f.metadata["unit"]
            a = getattr(self, name)
            if a.ndim == 1:
                out[f"{name} [{unit}]"] = a
            else:
                for j in range(a.shape[1]):
                    out[f"{name}{j + 1} [{unit}]"] = a[:, j]
        return out


METRIC_KEYS = (
    "k",
    "force_rms",
    "force_max",
    "force_band",
    "position_rms",
    "speed_rms",
    "ttr",
    "mean_force",
    "epsilon",
    "target_amplitude",
    "energy",
    "peak_torque",
    "torque_rms",
    "chatter",
    "saturation",
    "settling_time",
    "overshoot_pct",
    "sparc",
    "ldlj",
    "path_length_ratio",
)
"""The per-iteration keys of the JSON form (:meth:`IterationMetrics.to_dict`), in order."""


@dataclass(frozen=True)
class IterationMetrics:
    """The measures of one iteration of one controller (design section 10)."""

    k: int = _unit("1")
    """The iteration, 1-based."""
    force_rms: float = _unit("N·m")
    """√mean(e_F²), e_F = F_kd − F, both joints pooled [N·m]."""
    force_max: float = _unit("N·m")
    """max |e_F| [N·m]."""
    force_band: float = _unit("N·m")
    """max |e_F| after the start-up transient, t ≥ 0.1 s [N·m]."""
    position_rms: float = _unit("rad")
    """√mean(X²), X = q_d − q [rad]."""
    speed_rms: float = _unit("rad/s")
    """√mean(Ẋ²) [rad/s]."""
    ttr: float = _unit("1")
    """Trajectory tracking ratio Σ‖q̇(t_n)‖ / Σ‖q̇_d(t_n)‖ (design section 9)."""
    mean_force: float = _unit("N·m")
    """F̄ = mean |F| [N·m]."""
    epsilon: float = _unit("1")
    """Change of the target applied after this iteration (0 without adaptation)."""
    target_amplitude: float = _unit("N·m")
    """Target amplitude A_k of this iteration [N·m]."""
    energy: float = _unit(MIXED)
    """E_k = ∫ ½(wᵀK_P w + ẇᵀMẇ) dt [mixed (eq. 3)]."""
    peak_torque: float = _unit("N·m")
    """max |τ| over the samples and joints [N·m]."""
    torque_rms: float = _unit("N·m")
    """√mean(τ²) over the samples and joints [N·m]."""
    chatter: float = _unit("N·m")
    """mean |τ_n − τ_{n−1}| per step [N·m]."""
    saturation: float = _unit("1")
    """Fraction of the samples at which a joint saturated at ``robot.torque_max``."""
    settling_time: float | None = _unit("s")
    """Last entry into the ±5 % band around a constant F_kd [s] (None: never, or not constant)."""
    overshoot_pct: float | None = _unit("%")
    """Largest excursion from a constant F_kd once in the band [% of |F_kd|] (None: never in the
    band, or not constant)."""
    recovery: float | None = _unit("1")
    """The patient's recovery level r in this iteration (None when rom/effort are set directly)."""
    spasm: bool | None = _unit("1")
    """Whether this iteration had a spasm (None when unknown, as in a recording)."""
    x_t: float = _unit("1")
    """Normalised ΔTTR the fuzzy rules read after this iteration."""
    x_f: float = _unit("1")
    """Normalised relative ΔF̄ the fuzzy rules read after this iteration."""
    delta_epsilon: float = _unit("1")
    """The rules' output Δε before the limits."""
    learning_frozen: bool | None = _unit("1")
    """Whether the learning memory was frozen during this iteration (the learning stop; None
    when unknown)."""
    torque_limit_exceeded: bool | None = _unit("1")
    """Whether peak |τ| exceeded the safety flag ``session.torque_limit`` (None when unknown)."""
    sparc: float = _unit("1", math.nan)
    """Spectral arc length of the hand speed (:mod:`smoothness`)."""
    ldlj: float = _unit("1", math.nan)
    """Log dimensionless jerk of the hand (:mod:`smoothness`)."""
    path_length_ratio: float = _unit("1", math.nan)
    """Hand path length over the desired path's (:mod:`smoothness`)."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: the keys of :data:`METRIC_KEYS` first, then the rest.

        What is not known (a recording has no τ, w or learning state) is None, never NaN, False
        or 0.
        """
        # the fields are numbers, flags and None: their values as they are (``asdict`` would copy
        # each one, deeply, at some 50 times the cost)
        d = {k: None if isinstance(v, float) and not math.isfinite(v) else v
             for k, v in vars(self).items()}  # fmt: skip
        return {k: d[k] for k in METRIC_KEYS} | {k: v for k, v in d.items() if k not in METRIC_KEYS}


def metric_unit(key: str) -> str:
    """The unit of the per-iteration measure ``key`` (a field of :class:`IterationMetrics`),
    ``"1"`` if none.

    Read from the field's metadata, where each measure is declared.

    Design section 10.
    """
    return METRIC_UNITS.get(key, "1")


def trace_unit(name: str) -> str:
    """The unit of the per-sample signal ``name`` (a field of :class:`Trace`).

    Design section 7 (every controller reports τ, w, ẇ, σ̂ per sample) and 8.
    """
    return TRACE_UNITS[name]


_METRIC_FIELDS = {f.name: f for f in fields(IterationMetrics)}
METRIC_UNITS: MappingProxyType[str, str] = MappingProxyType(
    {k: str(_METRIC_FIELDS[k].metadata["unit"]) for k in (*METRIC_KEYS, *_METRIC_FIELDS)}
)
"""Read-only view of every :class:`IterationMetrics` field's unit, built from the fields'
metadata, in the order of :meth:`IterationMetrics.to_dict`."""

TRACE_UNITS: MappingProxyType[str, str] = MappingProxyType(
    {f.name: str(f.metadata["unit"]) for f in fields(Trace)}
)
"""Read-only view of every :class:`Trace` field's unit, built from their metadata."""


@dataclass(frozen=True)
class Iteration:
    """One iteration: its traces and its measures."""

    k: int
    """The iteration, 1-based."""
    trace: Trace
    """Its samples."""
    metrics: IterationMetrics
    """Its measures."""


@dataclass(frozen=True)
class ControllerRun:
    """The iterations of one controller in a session."""

    controller: str
    """``ilic`` or ``impedance``."""
    iterations: tuple[Iteration, ...]
    """The iterations completed; a diverged one is not among them."""
    diverged_at: int | None
    """The iteration k that diverged (the run stops there), or None."""
    diverged_trace: Trace | None
    """The samples recorded of the diverged iteration, up to the divergence."""

    @property
    def diverged(self) -> bool:
        """Whether an iteration diverged."""
        return self.diverged_at is not None

    @property
    def metrics(self) -> list[IterationMetrics]:
        """The measures of every completed iteration."""
        return [it.metrics for it in self.iterations]

    @property
    def measures(self) -> RunMeasures:
        """The run without its traces."""
        return RunMeasures(self.controller, tuple(self.metrics), self.diverged_at)

    def metric(self, name: str) -> np.ndarray:
        """The measure ``name`` (a field of :class:`IterationMetrics`) over the iterations,
        ``(k,)`` (None becomes NaN)."""
        return self.measures.metric(name)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of one run (``runs.<controller>`` of :meth:`SessionResult.to_dict`)."""
        return self.measures.to_dict()


@dataclass(frozen=True)
class RunMeasures:
    """The measures of one controller's iterations in a session, without their traces."""

    controller: str
    """``ilic`` or ``impedance``."""
    metrics: tuple[IterationMetrics, ...]
    """The measures of every completed iteration; a diverged one is not among them."""
    diverged_at: int | None
    """The iteration k that diverged (the run stops there), or None."""

    @property
    def diverged(self) -> bool:
        """Whether an iteration diverged."""
        return self.diverged_at is not None

    def metric(self, name: str) -> np.ndarray:
        """The measure ``name`` (a field of :class:`IterationMetrics`) over the iterations,
        ``(k,)`` (None becomes NaN)."""
        vals = [getattr(m, name) for m in self.metrics]
        return np.array([math.nan if v is None else v for v in vals], dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of one run (``runs.<controller>`` of :meth:`SessionMeasures.to_dict`)."""
        return {
            "diverged": self.diverged,
            "diverged_at": self.diverged_at,
            "iterations": [m.to_dict() for m in self.metrics],
        }


class _Diverges(Protocol):
    @property
    def diverged(self) -> bool: ...


_Run = TypeVar("_Run", bound=_Diverges)


class _ByController(Generic[_Run]):
    """A session's runs by controller: :class:`SessionResult`'s and :class:`SessionMeasures`'s."""

    runs: dict[str, _Run]

    @property
    def ilic(self) -> _Run:
        """The ILIC run."""
        return self.runs["ilic"]

    @property
    def impedance(self) -> _Run:
        """The traditional impedance run."""
        return self.runs["impedance"]

    @property
    def diverged(self) -> bool:
        """Whether any controller diverged."""
        return any(r.diverged for r in self.runs.values())


@dataclass(frozen=True)
class SessionResult(_ByController[ControllerRun]):
    """A session: the config it ran and one :class:`ControllerRun` per controller."""

    config: Config
    """The config the session ran."""
    runs: dict[str, ControllerRun]
    """``{controller: run}``, ``ilic`` and ``impedance``."""
    elapsed_s: float | None
    """Wall time of the computation [s] (None when unknown, as for a recording)."""

    @property
    def measures(self) -> SessionMeasures:
        """The session without its traces."""
        runs = {name: run.measures for name, run in self.runs.items()}
        return SessionMeasures(config=self.config, runs=runs, elapsed_s=self.elapsed_s)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of the session (:meth:`SessionMeasures.to_dict`)."""
        return self.measures.to_dict()


@dataclass(frozen=True)
class SessionMeasures(_ByController[RunMeasures]):
    """A session's measures without its traces: the config it ran and one :class:`RunMeasures`
    per controller (what :func:`~rehab_dashboard.core.simulation.measure_session` returns)."""

    config: Config
    """The config the session ran."""
    runs: dict[str, RunMeasures]
    """``{controller: run}``, ``ilic`` and ``impedance``."""
    elapsed_s: float | None
    """Wall time of the computation [s] (None when unknown)."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of the session: scenario, seed, config and each run's measures."""
        return {
            "scenario": self.config.scenario,
            "seed": self.config.session.seed,
            "config": self.config.to_flat(),
            "runs": {name: run.to_dict() for name, run in self.runs.items()},
        }
