"""The Python API's functions: a config from a scenario or a file, fuzzy evaluation, cohorts.

They sit above the layers (a config file is read by the library), and the package root exposes
them lazily, so that importing :mod:`rehab_dashboard.core.config` loads neither numba nor the
library.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from rehab_dashboard.core.config import Config, ConfigError
from rehab_dashboard.library.scenarios import load_config, scenario_config

__all__ = [
    "control_surface",
    "evaluate_fuzzy",
    "fit_twin",
    "import_recording",
    "make_config",
    "run_cohort",
]


def make_config(
    scenario: str | None = None,
    *,
    file: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    **keys: Any,
) -> Config:
    """A config from a scenario name or a file, then overrides.

    Overrides come as a mapping ``{"controller.kp": 12}`` or as keywords with a double
    underscore for the dot, ``controller__kp=12``. Bad values raise :class:`ConfigError`.

    Args:
        scenario: a scenario's name (``paper-variable-force``); None with no ``file``: the
            defaults.
        file: a TOML or JSON config file (or a session file) to start from instead.
        overrides: ``{"group.key": value}`` to set (text is parsed as ``--set`` parses it).
        **keys: more overrides, ``group__key=value``; they win over ``overrides``.
    """
    if scenario is not None and file is not None:
        raise ConfigError("make_config: give a scenario or a file, not both")
    if file is not None:
        cfg = load_config(file)
    elif scenario is not None:
        cfg = scenario_config(scenario)
    else:
        cfg = Config()
    merged = dict(overrides or {})
    merged.update({k.replace("__", "."): v for k, v in keys.items()})
    return cfg.with_overrides(merged)


def import_recording(
    path: str | Path,
    *,
    target: str | None = None,
    amplitude: float | None = None,
    config: Config | None = None,
    name: str | None = None,
    **units: Any,
) -> tuple[Any, Any]:
    """A recorded CSV log evaluated: ``(session, result)``, as ``rehab-dashboard import`` does.

    ``next_target(result)`` of :mod:`rehab_dashboard.library.importer` is the recommendation.

    Args:
        path: the CSV log.
        target: the target's profile, ``"constant"`` or ``"sinusoidal"``, for a log without
            Fkd1/Fkd2 columns (else the file's F_kd is the target); needs ``amplitude``.
        amplitude: the stated target's nominal amplitude [N·m].
        config: the fuzzy rules and the robot (None: the defaults).
        name: the session's name (None: the file's name without its suffix).
        **units: :class:`ImportOptions` fields, for columns whose header states no unit
            (``angle_unit="deg"``).
    """
    from rehab_dashboard.library.importer import ImportOptions, import_csv

    if (target is None) != (amplitude is None):
        raise ConfigError("import_recording: a stated target needs target and amplitude")
    stated = None if target is None or amplitude is None else (target, float(amplitude))
    return import_csv(
        path, config or Config(), name=name, options=ImportOptions(**units), target=stated
    )


def fit_twin(
    recording: Any,
    *,
    fit: str | Sequence[str] | None = None,
    per_repetition: bool = False,
    config: Config | None = None,
    target: str | None = None,
    amplitude: float | None = None,
    **units: Any,
) -> Any:
    """A patient twin fitted to a recording, as ``rehab-dashboard fit`` does (a ``TwinFit``).

    ``.session()`` is the twin as a session file, ``.to_dict()`` the numbers.

    Args:
        recording: a CSV log's path, a recording's session file (``.json``), or a
            :class:`~rehab_dashboard.library.recording.Recording`.
        fit: what to estimate (``"stiffness,rom"``, ``["damping"]``, ``"all"``; None: stiffness,
            damping, rom and effort).
        per_repetition: also fit each repetition alone, and look for stiffness bursts.
        config: the rest of the limb, the robot and the controller (None: the defaults).
        target: the target's profile, ``"constant"`` or ``"sinusoidal"``, for a log without
            Fkd1/Fkd2 columns; needs ``amplitude``.
        amplitude: the stated target's nominal amplitude [N·m].
        **units: :class:`ImportOptions` fields for a CSV log (``angle_unit="deg"``).
    """
    from rehab_dashboard.library.importer import ImportOptions, read_recording
    from rehab_dashboard.library.io import load_session
    from rehab_dashboard.library.recording import Recording
    from rehab_dashboard.library.twin import fit_twin as fit_recording

    if (target is None) != (amplitude is None):
        raise ConfigError("fit_twin: a stated target needs target and amplitude")
    rec = recording
    if not isinstance(rec, Recording):
        path = Path(rec)
        if path.suffix.lower() == ".json":
            saved = load_session(path)
            if saved.recording is None:
                raise ConfigError(f"{path}: a simulated session, not a recording")
            rec = saved.recording
        else:
            rec = read_recording(path, ImportOptions(**units))
    stated = None if target is None or amplitude is None else (target, float(amplitude))
    return fit_recording(
        rec, config or Config(), keys=fit, per_repetition=per_repetition, target=stated
    )


def run_cohort(spec: Any, **options: Any) -> Any:
    """A cohort's table as a pandas DataFrame; see :func:`cohort_run.run_cohort`.

    ``rd.run_cohort("spec.toml", out="runs/a", scheduler="dask")``; pandas loads on first use.

    Args:
        spec: a cohort spec file, its parsed tables, or a ``CohortSpec``.
        **options: the keywords of :func:`cohort_run.run_cohort` (``out``, ``scheduler``,
            ``workers``, ``resume``, ...); with ``out`` the directory also gets ``report.html``,
            unless ``report=False``.
    """
    from rehab_dashboard.library.cohort_run import run_cohort as run
    from rehab_dashboard.reporting.cohort_report import write_cohort_report

    report = options.pop("report", True)
    return run(spec, report=write_cohort_report if report else None, **options)


def evaluate_fuzzy(x_t: Any, x_f: Any, rules: Any = None) -> Any:
    """Δε of the fuzzy rules at normalised (x_T, x_F), scalars or arrays (paper section 2.1).

    Args:
        x_t: x_T, the normalised change of TTR, in [-1, 1] (clipped); a number or an array.
        x_f: x_F, the normalised relative change of F̄, broadcast against ``x_t``.
        rules: the rule table, 25 labels (None: the design's).
    """
    from rehab_dashboard.core.recovery import DEFAULT_RULES, evaluate

    return evaluate(x_t, x_f, DEFAULT_RULES if rules is None else rules)


def control_surface(n: int = 41, rules: Any = None) -> Any:
    """``(xs, ys, Z)``: Δε of the rules on an n×n grid; see :func:`recovery.control_surface`.

    Args:
        n: the grid's points per axis, at least 2.
        rules: the rule table, 25 labels (None: the design's).
    """
    from rehab_dashboard.core.recovery import DEFAULT_RULES
    from rehab_dashboard.core.recovery import control_surface as surface

    return surface(n, DEFAULT_RULES if rules is None else rules)
