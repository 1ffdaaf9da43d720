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

    The target is the file's Fkd1/Fkd2; a log without them needs ``target`` (``"constant"`` or
    ``"sinusoidal"``) and ``amplitude`` [N·m]. ``config`` gives the fuzzy rules and the robot
    (default: the defaults); ``units`` are :class:`ImportOptions` fields (``angle_unit="deg"``).
    ``next_target(result)`` of :mod:`rehab_dashboard.library.importer` is the recommendation.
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

    ``recording``: a CSV log's path, a recording's session file (``.json``), or a
    :class:`~rehab_dashboard.library.recording.Recording`. ``fit``: what to estimate
    (``"stiffness,rom"``, ``["damping"]``, ``"all"``; default stiffness, damping, rom and
    effort); ``config`` the rest of the limb, the robot and the controller (default: the
    defaults). ``.session()`` is the twin as a session file, ``.to_dict()`` the numbers.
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
    With ``out``, the directory also gets ``report.html`` (``report=False`` leaves it out).
    """
    from rehab_dashboard.library.cohort_run import run_cohort as run
    from rehab_dashboard.reporting.cohort_report import write_cohort_report

    report = options.pop("report", True)
    return run(spec, report=write_cohort_report if report else None, **options)


def evaluate_fuzzy(x_t: Any, x_f: Any, rules: Any = None) -> Any:
    """Δε of the fuzzy rules at normalised (x_T, x_F), scalars or arrays (paper section 2.1)."""
    from rehab_dashboard.core.recovery import DEFAULT_RULES, evaluate

    return evaluate(x_t, x_f, DEFAULT_RULES if rules is None else rules)


def control_surface(n: int = 41, rules: Any = None) -> Any:
    """``(xs, ys, Z)``: Δε of the rules on an n×n grid; see :func:`recovery.control_surface`."""
    from rehab_dashboard.core.recovery import DEFAULT_RULES
    from rehab_dashboard.core.recovery import control_surface as surface

    return surface(n, DEFAULT_RULES if rules is None else rules)
