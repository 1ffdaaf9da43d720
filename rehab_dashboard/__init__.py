"""rehab-dashboard: iterative learning impedance control of an upper-limb rehabilitation robot.

A notebook session::

    import rehab_dashboard as rd

    cfg = rd.make_config("paper-variable-force", controller__kp=12)
    result = rd.run_session(cfg)            # ILIC and traditional impedance, same seed
    result.ilic.metric("force_rms")         # per iteration
    result.ilic.iterations[-1].trace.F      # (1000, 2) interaction torque [N·m]
    rd.measure_session(cfg).ilic.metric("force_rms")  # the same, without the traces
    rd.control_surface(41, cfg.fuzzy.rules) # the fuzzy rules' Δε on a grid

The fuzzy functions load scikit-fuzzy on first use only.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from rehab_dashboard._version import __version__

if TYPE_CHECKING:
    from rehab_dashboard.api import (
        control_surface,
        evaluate_fuzzy,
        fit_twin,
        import_recording,
        make_config,
        run_cohort,
    )
    from rehab_dashboard.core.config import (
        LAWS,
        SCENARIOS,
        Config,
        ConfigError,
        param_table,
    )
    from rehab_dashboard.core.errors import RehabError
    from rehab_dashboard.core.simulation import (
        ControllerRun,
        Iteration,
        IterationMetrics,
        RunMeasures,
        SessionMeasures,
        SessionResult,
        Trace,
        measure_session,
        run_session,
    )
    from rehab_dashboard.library.scenarios import load_config

__all__ = [
    "LAWS",
    "SCENARIOS",
    "Config",
    "ConfigError",
    "ControllerRun",
    "Iteration",
    "IterationMetrics",
    "RehabError",
    "RunMeasures",
    "SessionMeasures",
    "SessionResult",
    "Trace",
    "__version__",
    "control_surface",
    "evaluate_fuzzy",
    "fit_twin",
    "import_recording",
    "load_config",
    "make_config",
    "measure_session",
    "param_table",
    "run_cohort",
    "run_session",
]

_HOME = {
    "LAWS": "rehab_dashboard.core.config",
    "SCENARIOS": "rehab_dashboard.core.config",
    "Config": "rehab_dashboard.core.config",
    "ConfigError": "rehab_dashboard.core.config",
    "param_table": "rehab_dashboard.core.config",
    "RehabError": "rehab_dashboard.core.errors",
    "load_config": "rehab_dashboard.library.scenarios",
    "ControllerRun": "rehab_dashboard.core.simulation",
    "Iteration": "rehab_dashboard.core.simulation",
    "IterationMetrics": "rehab_dashboard.core.simulation",
    "RunMeasures": "rehab_dashboard.core.simulation",
    "SessionMeasures": "rehab_dashboard.core.simulation",
    "SessionResult": "rehab_dashboard.core.simulation",
    "Trace": "rehab_dashboard.core.simulation",
    "run_session": "rehab_dashboard.core.simulation",
    "measure_session": "rehab_dashboard.core.simulation",
    "control_surface": "rehab_dashboard.api",
    "evaluate_fuzzy": "rehab_dashboard.api",
    "import_recording": "rehab_dashboard.api",
    "fit_twin": "rehab_dashboard.api",
    "make_config": "rehab_dashboard.api",
    "run_cohort": "rehab_dashboard.api",
}


def __getattr__(name: str) -> Any:
    """The public names load on first use (PEP 562): ``import rehab_dashboard`` stays light."""
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module 'rehab_dashboard' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
