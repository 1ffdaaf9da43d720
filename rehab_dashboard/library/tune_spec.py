"""A tuning spec: which fuzzy system to search, over which cohort, for which objective.

A tuning spec (TOML) names a cohort spec (:mod:`rehab_dashboard.library.cohort`) and says what to
search and what to minimise::

    name = "ward-tune"
    cohort = "cohort.toml"         # the search cohort's spec, relative to this file
    search = ["rules", "terms"]    # the rule table's conclusions and/or the Gaussian terms
    seed = 0                       # the sampler's seed
    trials = 100                   # unless --trials says otherwise
    controller = "ilic"            # whose runs the objective scores

    [objective]                    # Σ weight × mean over the cohort's runs; lower is better
    force_rms_last = 1.0           # the last iteration's force error RMS [N·m]
    peak_torque_last = 0.01        # its peak |τ| [N·m]
    converged = -1.0               # the fraction of runs that converged (rewarded)
    diverged = 100.0               # the fraction that diverged (their measures are left out)

    [validation]                   # the held-out cohort: the same spec, other patients
    seed = 1001                    # its cohort seed (patients drawn from it are not searched)
    n = 100                        # its patients (default: the search cohort's n)

The system searched is the one the cohort's base config runs (``fuzzy.system``, else the design's
5×5 one); the base must have ``fuzzy.enabled = true``. ``rules`` searches every rule's
conclusion among the output's terms; ``terms`` every ``gaussmf`` term's centre (within its
variable's range) and width σ (2 % to 100 % of the range). Every key is checked; a bad one is
refused in one line naming it.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rehab_dashboard.core.config import ConfigError
from rehab_dashboard.core.config.fields import cut, echo
from rehab_dashboard.core.config.fuzzy_system import FuzzySystem
from rehab_dashboard.core.controllers import LEARNER
from rehab_dashboard.core.recovery.systems import system_of
from rehab_dashboard.library.cohort import CohortSpec, load_spec, parse_spec
from rehab_dashboard.library.strict_read import read_limited

__all__ = ["MAX_TRIALS", "OBJECTIVE_COLUMNS", "TuneSpec", "load_tune_spec", "parse_tune_spec"]

OBJECTIVE_COLUMNS = {
    "force_rms_first": "force error RMS at k = 1 [N·m]",
    "force_rms_last": "force error RMS at the last k [N·m]",
    "peak_torque_last": "peak |τ| at the last k [N·m]",
    "converged": "fraction of runs converged [1]",
    "diverged": "fraction of runs diverged [1]",
}
"""The per-run measures an objective may weigh (columns of the cohort's run summary)."""
MAX_TRIALS = 100_000
_TOP = ("name", "cohort", "search", "seed", "trials", "controller", "objective", "validation")


@dataclass(frozen=True)
class TuneSpec:
    """A parsed tuning spec (see the module docstring)."""

    name: str
    """The spec's name."""
    cohort: CohortSpec
    """The search cohort."""
    validation: CohortSpec
    """The held-out cohort: the same spec with its own seed and n."""
    search: tuple[str, ...]
    """What is searched: ``rules``, ``terms`` or both."""
    seed: int
    """The sampler's seed."""
    trials: int
    """How many trials a run makes (``--trials`` overrides)."""
    controller: str
    """The controller whose outcome the objective reads."""
    objective: tuple[tuple[str, float], ...]
    """(column, weight) pairs, in the spec's order."""

    @property
    def system(self) -> FuzzySystem:
        """The system the search starts from (the cohort's base)."""
        return system_of(self.cohort.base.fuzzy)

    def to_dict(self) -> dict[str, Any]:
        """The canonical JSON form: two specs run the same search iff these are equal."""
        return {
            "name": self.name,
            "cohort": self.cohort.to_dict(),
            "validation": self.validation.to_dict(),
            "search": list(self.search),
            "seed": self.seed,
            "controller": self.controller,
            "objective": [list(p) for p in self.objective],
        }


def load_tune_spec(path: str | Path) -> tuple[TuneSpec, str]:
    """The spec in a TOML file and the file's text; a bad one raises :class:`ConfigError`.

    Args:
        path: the spec file.
    """
    p = Path(path)
    data = read_limited(p, 1024 * 1024, "tune spec", ConfigError)
    text = data.decode("utf-8", errors="replace")
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(
            f"tune spec: {cut(str(p))}: not TOML ({exc}); allowed: a TOML file"
        ) from None
    return parse_tune_spec(table, root=p.parent), text


def _int(key: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ConfigError(
            f"{key}: {echo(value)} is out of range; allowed: an integer in [{lo}, {hi}]"
        )
    return value


def parse_tune_spec(data: Mapping[str, Any], *, root: str | Path = ".") -> TuneSpec:
    """A :class:`TuneSpec` from the spec's tables; the cohort path is relative to ``root``.

    Args:
        data: the spec's tables (TOML read).
        root: the folder relative paths start from.
    """
    for key in data:
        if key not in _TOP:
            raise ConfigError(
                f"{cut(str(key))}: unknown key of a tune spec; allowed: {', '.join(_TOP)}"
            )
    ref = data.get("cohort")
    if isinstance(ref, str):
        cohort, _ = load_spec(Path(root) / ref)
    elif isinstance(ref, Mapping):
        cohort = parse_spec(ref, root=root)
    else:
        raise ConfigError(f"cohort: {echo(ref)}; allowed: a cohort spec file, or a [cohort] table")
    if not cohort.base.fuzzy.enabled:
        raise ConfigError(
            "cohort: fuzzy.enabled is false in its base; allowed: true (the rules act only when "
            "the adaptation runs)"
        )
    search = data.get("search", ["rules"])
    if isinstance(search, str):
        search = [search]
    if (
        not isinstance(search, list)
        or not search
        or any(s not in ("rules", "terms") for s in search)
    ):
        raise ConfigError(f"search: {echo(search)}; allowed: a list of rules | terms")
    system = system_of(cohort.base.fuzzy)
    if "terms" in search and not any(
        t.kind == "gaussmf" for v in (*system.inputs, system.output) for t in v.terms
    ):
        raise ConfigError("search: terms, but the system has no gaussmf term; allowed: rules")
    controller = data.get("controller", LEARNER)
    if controller not in cohort.controllers:
        raise ConfigError(
            f"controller: {echo(controller)} is not run by the cohort; allowed: "
            f"{' | '.join(cohort.controllers)}"
        )
    table = data.get("objective", {"force_rms_last": 1.0, "diverged": 100.0})
    if not isinstance(table, Mapping) or not table:
        raise ConfigError(f"objective: {echo(table)}; allowed: a table of measure = weight")
    objective = []
    for col, w in table.items():
        if col not in OBJECTIVE_COLUMNS:
            raise ConfigError(
                f"objective.{cut(str(col))}: unknown measure; allowed: "
                + ", ".join(OBJECTIVE_COLUMNS)
            )
        if isinstance(w, bool) or not isinstance(w, int | float) or not abs(w) <= 1e6:
            raise ConfigError(
                f"objective.{col}: {echo(w)} is not allowed; allowed: a weight in [-1e6, 1e6]"
            )
        objective.append((str(col), float(w)))
    val = data.get("validation", {})
    if not isinstance(val, Mapping) or any(k not in ("seed", "n") for k in val):
        raise ConfigError(f"validation: {echo(val)}; allowed: a table with seed and n")
    vseed = _int("validation.seed", val.get("seed", cohort.seed + 1), 0, 2**63 - 1)
    if vseed == cohort.seed:
        raise ConfigError(
            f"validation.seed: {vseed} is the search cohort's seed; allowed: another seed (the "
            "validation patients must not be the searched ones)"
        )
    vn = _int("validation.n", val.get("n", cohort.n), 1, 100_000)
    from dataclasses import replace

    return TuneSpec(
        name=str(data.get("name", f"{cohort.name}-tune"))[:200],
        cohort=cohort,
        validation=replace(cohort, seed=vseed, n=vn, name=f"{cohort.name} (validation)"),
        search=tuple(dict.fromkeys(search)),
        seed=_int("seed", data.get("seed", 0), 0, 2**32 - 1),
        trials=_int("trials", data.get("trials", 100), 1, MAX_TRIALS),
        controller=str(controller),
        objective=tuple(objective),
    )
