"""A whole session's parameters (:class:`Config`) and the table of every key (:func:`param_table`).

A :class:`Config` is built from the defaults, a nested mapping (what a TOML/JSON file holds; the
library reads the files) or flat ``{"group.key": value}`` overrides; every value is validated where
it is set.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Self

from rehab_dashboard.core.config.fields import (
    ParamGroup,
    ParamInfo,
    allowed_text,
    check_field,
    cut,
    echo,
    field_kind,
    parse_value,
)
from rehab_dashboard.core.config.fuzzy_system import parse_system, range_note
from rehab_dashboard.core.config.groups import (
    GROUPS,
    ControllerParams,
    DisturbanceParams,
    ExerciseParams,
    FuzzyParams,
    LimbParams,
    RobotParams,
    SensingParams,
    SessionParams,
)
from rehab_dashboard.core.config.texts import KEY_TEXTS
from rehab_dashboard.core.errors import ConfigError

__all__ = ["Config", "param_table"]


@dataclass(frozen=True)
class Config:
    """A whole session's parameters; derive variants with :meth:`with_overrides`."""

    robot: RobotParams = field(default_factory=RobotParams)
    """The two-link robot (``robot.*``)."""
    limb: LimbParams = field(default_factory=LimbParams)
    """The impaired limb (``limb.*``)."""
    exercise: ExerciseParams = field(default_factory=ExerciseParams)
    """The exercise: target and start (``exercise.*``)."""
    controller: ControllerParams = field(default_factory=ControllerParams)
    """The controllers' gains and the ILIC law (``controller.*``)."""
    fuzzy: FuzzyParams = field(default_factory=FuzzyParams)
    """The fuzzy adaptation of the target (``fuzzy.*``)."""
    sensing: SensingParams = field(default_factory=SensingParams)
    """The force filter and the encoder noise (``sensing.*``)."""
    disturbance: DisturbanceParams = field(default_factory=DisturbanceParams)
    """The disturbance torque τ_d (``disturbance.*``)."""
    session: SessionParams = field(default_factory=SessionParams)
    """Iterations, seed, time step and integrator (``session.*``)."""
    scenario: str = "custom"
    """The scenario this config started from (informative only)."""

    def __post_init__(self) -> None:
        """Refuse combinations of keys that cannot mean what they say."""
        limb = self.limb
        if limb.recovery_end is not None and limb.recovery is None:
            raise ConfigError(
                f"limb.recovery_end: {echo(limb.recovery_end)} needs limb.recovery (the level at "
                "the first iteration); allowed: set both, or neither"
            )

    def notes(self) -> list[str]:
        """Combinations that are allowed but probably not meant (printed by the CLI)."""
        out = []
        if self.fuzzy.system:
            note = range_note(parse_system(self.fuzzy.system))
            if note:
                out.append(note)
        if self.limb.spasm_iteration > self.session.iterations:
            out.append(
                f"limb.spasm_iteration = {self.limb.spasm_iteration} is beyond "
                f"session.iterations = {self.session.iterations}: no spasm in this session"
            )
        return out

    # -- building -------------------------------------------------------------------------
    @classmethod
    def from_flat(cls, values: Mapping[str, Any], *, scenario: str = "custom") -> Self:
        """A config from the defaults and the ``{"group.key": value}`` pairs ``values`` (text
        parsed as on the command line), named ``scenario``."""
        return cls(scenario=scenario).with_overrides(values)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, scenario: str | None = None) -> Self:
        """A config from a nested mapping ``data`` = ``{"controller": {"kp": 12}, ...}`` (a TOML
        file), named ``scenario`` or else by the mapping's own ``scenario`` key.

        A file's values are taken as they are typed: a string where a number or a boolean belongs
        (``kp = "12"``) is refused, not converted (only the command line's ``--set`` parses text).
        """
        flat: dict[str, Any] = {}
        name = data.get("scenario", "custom")
        for group, sub in data.items():
            if group in ("scenario", "name", "description"):
                continue
            if group not in GROUPS:
                raise ConfigError(
                    f"{cut(str(group))}: unknown section; allowed: {', '.join(GROUPS)}"
                )
            if not isinstance(sub, Mapping):
                raise ConfigError(
                    f"{group}: {echo(sub)} is not a table of keys; allowed: a table of keys"
                )
            for key, value in sub.items():
                flat[f"{group}.{key}"] = value
        if not isinstance(name, str) or len(name) > 200:
            raise ConfigError(
                f"scenario: {echo(name)} is not a name; allowed: text of ≤ 200 characters"
            )
        return cls(scenario=scenario or name)._with(flat, strict=True)

    def with_overrides(self, values: Mapping[str, Any], *, scenario: str | None = None) -> Self:
        """A copy with the ``values`` ``{"group.key": value}`` replaced; values may be strings
        (CLI form). ``scenario``, when given, names the copy."""
        return self._with(values, strict=False, scenario=scenario)

    def with_file_values(self, values: Mapping[str, Any]) -> Self:
        """A copy with the ``values`` ``{"group.key": value}`` replaced, as a file types them: a
        string where a number or a boolean belongs is refused, not parsed."""
        return self._with(values, strict=True)

    def _with(
        self, values: Mapping[str, Any], *, strict: bool, scenario: str | None = None
    ) -> Self:
        groups: dict[str, dict[str, Any]] = {}
        for key, value in values.items():
            group, name = _split_key(key)
            groups.setdefault(group, {})[name] = value
        changes = {}
        for group, kv in groups.items():
            current = getattr(self, group)
            hinted = {
                k: v if strict else _coerce(f"{group}.{k}", v, _field(group, k))
                for k, v in kv.items()
            }
            changes[group] = _replaced(group, current, hinted)
        if scenario is not None:
            changes["scenario"] = scenario
        return dataclasses.replace(self, **changes)

    # -- reading --------------------------------------------------------------------------
    def to_flat(self) -> dict[str, Any]:
        """``{"group.key": value}`` for every parameter (JSON-ready: tuples become lists)."""
        out: dict[str, Any] = {}
        for group in GROUPS:
            sub = getattr(self, group)
            for f in dataclasses.fields(sub):
                v = getattr(sub, f.name)
                out[f"{group}.{f.name}"] = list(v) if isinstance(v, tuple) else v
        return out

    def to_mapping(self) -> dict[str, Any]:
        """The nested form written to TOML/JSON files (``None`` values omitted)."""
        out: dict[str, Any] = {"scenario": self.scenario}
        for key, value in self.to_flat().items():
            group, name = key.split(".", 1)
            if value is not None:
                out.setdefault(group, {})[name] = value
        return out

    def get(self, key: str) -> Any:
        """The value of the ``key`` ``"group.key"``."""
        group, name = _split_key(key)
        return getattr(getattr(self, group), name)

    def diff(self, other: Config) -> dict[str, tuple[Any, Any]]:
        """Keys whose values differ from ``other``'s: ``{key: (self's, other's)}``."""
        a, b = self.to_flat(), other.to_flat()
        return {k: (a[k], b[k]) for k in a if a[k] != b[k]}


def _replaced(name: str, group: Any, values: Mapping[str, Any]) -> Any:
    """``dataclasses.replace(group, **values)`` of the group ``name``, already checked: the
    ``values`` are checked as the group's ``__post_init__`` checks them (in the fields' order,
    the same refusals), the other fields kept as they were checked. A group with checks of its
    own (the fuzzy system) is made anew."""
    cls = type(group)
    if cls.__post_init__ is not ParamGroup.__post_init__:
        return dataclasses.replace(group, **values)
    new = object.__new__(cls)
    new.__dict__.update(group.__dict__)
    for key, f in _FIELDS[name].items():
        if key in values:
            object.__setattr__(new, key, check_field(f"{name}.{key}", values[key], f))
    return new


_FIELDS = {group: {f.name: f for f in dataclasses.fields(cls)} for group, cls in GROUPS.items()}
"""Each group's fields by name, in their order."""


def _split_key(key: str) -> tuple[str, str]:
    group, _, name = key.partition(".")
    if group not in GROUPS or not name:
        raise ConfigError(f"{cut(key)}: unknown key; allowed sections: {', '.join(GROUPS)}")
    if name not in _FIELDS[group]:
        raise ConfigError(
            f"{cut(key)}: unknown key; allowed in {group}: {', '.join(sorted(_FIELDS[group]))}"
        )
    return group, name


def _field(group: str, name: str) -> dataclasses.Field[Any]:
    return _FIELDS[group][name]


def _coerce(key: str, value: Any, f: dataclasses.Field[Any]) -> Any:
    """Strings from the command line become the field's type; other values pass through."""
    if not isinstance(value, str):
        return value
    kind = field_kind(f)
    return parse_value(key, value, kind, optional=bool(f.metadata["optional"]),
                       is_rules=f.name == "rules",
                       allowed=allowed_text(f.metadata, kind))  # fmt: skip


def param_table(cfg: Config) -> list[ParamInfo]:
    """Every key with its value, unit, allowed range, description, label and help text.

    Design section 12.

    Args:
        cfg: the config whose values the table lists.
    """
    rows = []
    for group, cls in GROUPS.items():
        sub = getattr(cfg, group)
        for f in dataclasses.fields(cls):
            value = getattr(sub, f.name)
            key = f"{group}.{f.name}"
            text = KEY_TEXTS.get(key)
            rows.append(
                ParamInfo(
                    key=key,
                    value=value,
                    unit=f.metadata["unit"],
                    allowed=allowed_text(f.metadata, field_kind(f)),
                    doc=f.metadata["doc"],
                    label=text.label if text is not None else key,
                    help=text.help if text is not None else f.metadata["doc"],
                )
            )
    return rows
