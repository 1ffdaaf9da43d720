"""A cohort spec: its parsing and checking, and each patient's parameters drawn from it.

The spec's format and how patients draw their parameters are described in
:mod:`rehab_dashboard.library.cohort`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.special import ndtr, ndtri

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.core.config.fields import cut, echo
from rehab_dashboard.core.controllers import CONTROLLERS
from rehab_dashboard.library.scenarios import load_config, scenario_config
from rehab_dashboard.library.strict_read import (
    MAX_CONFIG_BYTES,
    decode_text,
    parse_toml,
    read_limited,
)

__all__ = [
    "MAX_PATIENTS",
    "CohortSpec",
    "Vary",
    "load_spec",
    "parse_spec",
    "patient_config",
    "patient_rng",
    "patient_values",
]

MAX_PATIENTS = 10_000_000
"""The most patients a spec may ask for."""

_TOP_KEYS = ("name", "description", "scenario", "config", "n", "seed", "controllers", "set",
             "vary", "converged_ratio")  # fmt: skip
_DIST_FIELDS = {
    "uniform": ("dist", "low", "high"),
    "normal": ("dist", "mean", "std", "low", "high"),
}


@dataclass(frozen=True)
class Vary:
    """How one config key varies across patients."""

    key: str
    """The config key, e.g. ``limb.recovery``."""
    kind: str
    """``uniform``, ``normal``, ``choice`` or ``grid``."""
    low: float = math.nan
    """Lower bound of a uniform or truncated normal draw (the key's unit)."""
    high: float = math.nan
    """Upper bound of a uniform or truncated normal draw (the key's unit)."""
    mean: float = math.nan
    """Mean of a normal draw before truncation (the key's unit)."""
    std: float = math.nan
    """Standard deviation of a normal draw before truncation (the key's unit)."""
    values: tuple[Any, ...] = ()
    """The values of a choice or a grid."""
    integer: bool = False
    """Whether the key takes integers (a uniform draw is then an integer in [low, high])."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (in a cohort's ``manifest.json``)."""
        d = dataclasses.asdict(self)
        return {k: v for k, v in d.items() if not (isinstance(v, float) and math.isnan(v))}


@dataclass(frozen=True)
class CohortSpec:
    """A parsed, validated cohort spec (see the module docstring)."""

    base: Config
    """The config every patient starts from (scenario or file, then ``[set]``)."""
    n: int
    """Patients per grid cell (all patients without a grid)."""
    seed: int
    """The cohort's seed: patient i draws from ``SeedSequence(seed, spawn_key=(i,))``."""
    controllers: tuple[str, ...]
    """The controllers every patient runs, on the same draws."""
    vary: tuple[Vary, ...]
    """The varied keys, in the order of the spec."""
    name: str = "cohort"
    """A title for the report."""
    converged_ratio: float = 0.5
    """A run converged if it did not diverge and its last force error RMS is at most this
    fraction of its first [1]."""

    @property
    def cells(self) -> int:
        """Cells of the grid (1 without grid keys)."""
        return math.prod(len(v.values) for v in self.vary if v.kind == "grid")

    @property
    def patients(self) -> int:
        """Patients in the cohort: ``n`` per grid cell."""
        return self.n * self.cells

    @property
    def iterations(self) -> int:
        """Iterations per patient and controller (``session.iterations``, unless varied)."""
        return int(self.base.session.iterations)

    @property
    def keys(self) -> tuple[str, ...]:
        """The per-patient parameter columns: ``session.seed``, then the varied keys."""
        return ("session.seed", *(v.key for v in self.vary if v.key != "session.seed"))

    def to_dict(self) -> dict[str, Any]:
        """The canonical JSON form: two specs run the same cohort iff these are equal."""
        return {
            "name": self.name,
            "base": self.base.to_mapping(),
            "n": self.n,
            "seed": self.seed,
            "controllers": list(self.controllers),
            "vary": [v.to_dict() for v in self.vary],
            "converged_ratio": self.converged_ratio,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> CohortSpec:
        """Back from :meth:`to_dict`'s ``data`` (a cohort directory's ``manifest.json``)."""
        vary = tuple(
            Vary(**{**v, "values": tuple(v.get("values", ()))}) for v in data["vary"]
        )  # fmt: skip
        return cls(
            base=Config.from_mapping(data["base"]),
            n=int(data["n"]),
            seed=int(data["seed"]),
            controllers=tuple(data["controllers"]),
            vary=vary,
            name=str(data.get("name", "cohort")),
            converged_ratio=float(data.get("converged_ratio", 0.5)),
        )


# -- parsing ---------------------------------------------------------------------------------------
def load_spec(path: str | Path) -> tuple[CohortSpec, str]:
    """The spec in the TOML file ``path`` and the file's text; a bad one raises
    :class:`ConfigError`."""
    p = Path(path)
    where = f"spec: {echo(str(p))}"
    text = decode_text(read_limited(p, MAX_CONFIG_BYTES, "spec: file"), where)
    data = parse_toml(text, where)
    return parse_spec(data, root=p.parent), text


def _flatten(table: Mapping[str, Any], prefix: str, *, leaf: Any) -> dict[str, Any]:
    """Nested tables ``{"limb": {"recovery": x}}`` as ``{"limb.recovery": x}``."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        full = f"{prefix}{key}"
        if isinstance(value, Mapping) and not leaf(value):
            out.update(_flatten(value, f"{full}.", leaf=leaf))
        else:
            out[full] = value
    return out


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(
            f"{where}: {echo(value)} is not a finite number; allowed: a finite number"
        )
    return float(value)


def parse_spec(data: Mapping[str, Any], *, root: str | Path = ".") -> CohortSpec:
    """A :class:`CohortSpec` from the spec's tables ``data``; ``config`` paths are relative to
    ``root``.

    Refuses, in one line naming the key: an unknown key, a bound or value outside the config
    key's allowed range (the config's own message), ``n`` < 1, a bad distribution.
    """
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(
                f"{cut(str(key))}: unknown key of a cohort spec; allowed: {', '.join(_TOP_KEYS)}"
            )
    if "scenario" in data and "config" in data:
        raise ConfigError("config: give a scenario or a config file, not both")
    if "config" in data:
        if not isinstance(data["config"], str):
            raise ConfigError(
                f"config: {echo(data['config'])} is not a file name; allowed: a file name"
            )
        base = load_config(Path(root) / data["config"])
    elif "scenario" in data:
        if not isinstance(data["scenario"], str):
            raise ConfigError(
                f"scenario: {echo(data['scenario'])} is not a name; allowed: a scenario name"
            )
        base = scenario_config(data["scenario"])
    else:
        base = Config()
    sets = data.get("set", {})
    if not isinstance(sets, Mapping):
        raise ConfigError(f"set: {echo(sets)} is not allowed; allowed: a table of config keys")
    base = base.with_file_values(_flatten(sets, "", leaf=lambda _v: False))

    n = data.get("n", 1)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_PATIENTS:
        raise ConfigError(
            f"n: {echo(n)} is out of range; allowed: an integer in [1, {MAX_PATIENTS}]"
        )
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise ConfigError(
            f"seed: {echo(seed)} is out of range; allowed: an integer in [0, 2^63 - 1]"
        )
    controllers = data.get("controllers", list(CONTROLLERS))
    if isinstance(controllers, str):
        controllers = [controllers]
    if not isinstance(controllers, list) or not controllers:
        raise ConfigError(
            f"controllers: {echo(controllers)} is not a list; allowed: a list of controllers"
        )
    for c in controllers:
        if c not in CONTROLLERS:
            raise ConfigError(
                f"controllers: {echo(c)} is not known; allowed: {', '.join(CONTROLLERS)}"
            )
    if len(set(controllers)) != len(controllers):
        raise ConfigError(
            f"controllers: {echo(controllers)} names a controller twice; allowed: each once"
        )
    ratio = data.get("converged_ratio", 0.5)
    if _number("converged_ratio", ratio) <= 0 or ratio > 1:
        raise ConfigError(f"converged_ratio: {echo(ratio)} is out of range; allowed: (0, 1]")
    table = data.get("vary", {})
    if not isinstance(table, Mapping):
        raise ConfigError(f"vary: {echo(table)} is not allowed; allowed: a table of config keys")
    vary = tuple(
        _parse_vary(key, rule, base)
        for key, rule in _flatten(
            table, "", leaf=lambda v: any(k in v for k in ("dist", "choice", "grid"))
        ).items()
    )
    name = data.get("name", base.scenario)
    spec = CohortSpec(
        base=base,
        n=n,
        seed=seed,
        controllers=tuple(controllers),
        vary=vary,
        name=str(name),
        converged_ratio=float(ratio),
    )
    if spec.patients > MAX_PATIENTS:
        raise ConfigError(
            f"n: {n} patients × {spec.cells} grid cells is out of range; allowed: at most "
            f"{MAX_PATIENTS} patients"
        )
    patient_config(spec, 0)  # combinations of keys the config refuses (e.g. recovery_end alone)
    return spec


def _parse_vary(key: str, rule: Any, base: Config) -> Vary:
    where = f"vary.{key}"
    base.get(key)  # an unknown key: the config's message, naming it
    if not isinstance(rule, Mapping):
        raise ConfigError(f"{where}: {echo(rule)} is not a rule; allowed: {{dist = ...}}, "
                          "{choice = [...]} or {grid = [...]}")  # fmt: skip
    current = base.get(key)
    integer = isinstance(current, int) and not isinstance(current, bool)
    for list_kind in ("choice", "grid"):
        if list_kind in rule:
            extra = [k for k in rule if k != list_kind]
            if extra:
                raise ConfigError(f"{where}: unknown field {echo(extra[0])}; allowed: {list_kind}")
            values = rule[list_kind]
            if not isinstance(values, list) or not values:
                raise ConfigError(
                    f"{where}.{list_kind}: {echo(values)} is not allowed; allowed: a non-empty list"
                )
            for v in values:
                base.with_file_values({key: v})  # the config's range message
            frozen = tuple(tuple(v) if isinstance(v, list) else v for v in values)
            return Vary(key=key, kind=list_kind, values=frozen, integer=integer)
    dist = rule.get("dist")
    if not isinstance(dist, str) or dist not in _DIST_FIELDS:  # a list or table: not a name
        raise ConfigError(f"{where}.dist: {echo(dist)} is not known; allowed: uniform | normal")
    allowed = _DIST_FIELDS[dist]
    for k in rule:
        if k not in allowed:
            raise ConfigError(f"{where}: unknown field {echo(k)}; allowed: {', '.join(allowed)}")
    for k in allowed:
        if k not in rule:
            raise ConfigError(f"{where}.{k}: missing; a {dist} rule needs {', '.join(allowed[1:])}")
    if isinstance(current, str | bool | tuple):
        raise ConfigError(f"{where}: {key} is not numeric; allowed: {{choice = [...]}}")
    low, high = _number(f"{where}.low", rule["low"]), _number(f"{where}.high", rule["high"])
    if low > high:
        raise ConfigError(f"{where}: low {low:g} is above high {high:g}; allowed: low ≤ high")
    for bound in (rule["low"], rule["high"]):
        base.with_file_values({key: bound})  # the config's range message, with the value as given
    if integer and not (low.is_integer() and high.is_integer()):
        raise ConfigError(f"{where}: {key} takes integers; allowed: integer low and high")
    if dist == "uniform":
        return Vary(key=key, kind="uniform", low=low, high=high, integer=integer)
    if integer:
        raise ConfigError(f"{where}: {key} takes integers; allowed: uniform, choice or grid")
    mean, std = _number(f"{where}.mean", rule["mean"]), _number(f"{where}.std", rule["std"])
    if std <= 0:
        raise ConfigError(f"{where}.std: {std:g} is out of range; allowed: (0, inf)")
    return Vary(key=key, kind="normal", low=low, high=high, mean=mean, std=std)


# -- patients --------------------------------------------------------------------------------------
def patient_rng(seed: int, i: int) -> np.random.Generator:
    """Patient ``i``'s generator: the i-th child of ``SeedSequence(seed)`` of the cohort's
    ``seed``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i,)))


def patient_values(spec: CohortSpec, i: int) -> dict[str, Any]:
    """Patient ``i``'s ``{config key: value}`` in the cohort ``spec``: ``session.seed`` and every
    varied key."""
    if not 0 <= i < spec.patients:
        raise ConfigError(f"patient: {i} is out of range; allowed: [0, {spec.patients - 1}]")
    rng = patient_rng(spec.seed, i)
    values: dict[str, Any] = {"session.seed": int(rng.integers(0, 2**32))}
    cell = i % spec.cells
    grid = [v for v in spec.vary if v.kind == "grid"]
    stride = spec.cells
    for v in grid:
        stride //= len(v.values)
        values[v.key] = v.values[(cell // stride) % len(v.values)]
    for v in spec.vary:
        if v.kind == "uniform":
            if v.integer:
                values[v.key] = int(rng.integers(int(v.low), int(v.high) + 1))
            else:
                values[v.key] = float(rng.uniform(v.low, v.high))
        elif v.kind == "normal":
            a, b = ndtr((v.low - v.mean) / v.std), ndtr((v.high - v.mean) / v.std)
            u = float(rng.uniform())
            x = v.mean + v.std * float(ndtri(a + u * (b - a)))
            values[v.key] = min(max(x, v.low), v.high)  # the tails' rounding stays inside
        elif v.kind == "choice":
            values[v.key] = v.values[int(rng.integers(0, len(v.values)))]
    return values


def patient_config(spec: CohortSpec, i: int) -> Config:
    """Patient ``i``'s whole config: the base of ``spec`` with its values
    (:func:`patient_values`)."""
    return spec.base.with_overrides(patient_values(spec, i), scenario=f"{spec.name} patient {i}")
