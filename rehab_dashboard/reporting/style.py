"""The words, colours and sizes every figure and table shares: one table of each.

What a person reads for a controller and its colour come from the core's controller descriptors
(:data:`CONTROLLER_SPECS`); this module adds the recorded run, the other colours (the same in the
dashboard, the sidebar's comparison and the reports), the dash of each side of a comparison
(A solid, B dashed), the words and units of every measure (``force error RMS [N·m]``, never
``force_rms``) and the font sizes.
"""

from __future__ import annotations

from rehab_dashboard.core.controllers import CONTROLLER_NAMES, CONTROLLER_SPECS
from rehab_dashboard.core.simulation import METRIC_UNITS, TRACE_UNITS

__all__ = [
    "COLOURS",
    "FONT_PX",
    "LABEL_COLOURS",
    "LABEL_TEXT",
    "METRIC_WORDS",
    "RUN_NAMES",
    "SIDE_DASH",
    "SIDE_DASH_PX",
    "TITLE_PX",
    "colour",
    "metric_label",
    "run_name",
    "unit_of",
]

FONT_PX = 12
"""Font size of ticks, legends and axis titles [px] (the issue's floor is 11 px)."""

TITLE_PX = 13
"""Font size of figure and panel titles [px]."""

RUN_NAMES = {**CONTROLLER_NAMES, "recorded": "recorded"}
"""What a person reads for each run: ILIC, traditional, recorded."""

COLOURS = {
    **{name: spec.colour for name, spec in CONTROLLER_SPECS.items()},
    "recorded": "#2ca02c",
    "target": "#444444",
    "desired": "#555555",
    "cursor": "#d62728",
    "spasm": "rgba(214, 39, 40, 0.12)",
    "safety": "#d62728",
    "actuator": "#7f3fbf",
    "converged": "#2ca02c",
    "diverged": "#d62728",
}
"""Line colours: one per run, the target and desired motion, the cursor, the spasm band, the
safety flag (session.torque_limit) and the actuator limit (robot.torque_max)."""

SIDE_DASH = {"A": "solid", "B": "dash"}
"""Plotly dash of each side of a comparison."""

SIDE_DASH_PX = {"A": [], "B": [6, 4]}
"""The same as canvas dash patterns (uPlot) [px]."""

LABEL_COLOURS = {
    "NB": "#b2182b",
    "NS": "#ef8a62",
    "ZE": "#d9d9d9",
    "PS": "#67a9cf",
    "PB": "#2166ac",
}
"""Colour of each fuzzy label NB … PB (negative red, positive blue)."""

LABEL_TEXT = {"NB": "#fff", "NS": "#111", "ZE": "#111", "PS": "#111", "PB": "#fff"}
"""Text colour readable on each label's colour."""

METRIC_WORDS = {
    "k": "iteration k",
    "force_rms": "force error RMS",
    "force_max": "force error max",
    "force_band": "force error band (max, t ≥ 0.1 s)",
    "position_rms": "position error RMS",
    "speed_rms": "speed error RMS",
    "ttr": "tracking ratio TTR",
    "mean_force": "mean |F| F̄",
    "epsilon": "target change ε",
    "target_amplitude": "target A_k",
    "energy": "energy E_k",
    "peak_torque": "peak |τ|",
    "torque_rms": "τ RMS",
    "chatter": "τ chatter",
    "saturation": "at actuator limit",
    "settling_time": "settling time",
    "overshoot_pct": "overshoot",
    "sparc": "smoothness SPARC",
    "ldlj": "jerk LDLJ",
    "path_length_ratio": "hand path length ratio",
    "recovery": "recovery",
    "x_t": "x_T",
    "x_f": "x_F",
    "delta_epsilon": "Δε",
}
"""The words of every per-iteration measure, as the dashboard shows them."""


def run_name(run: str) -> str:
    """What a person reads for run ``run`` (``ilic`` → ILIC): a controller's label as its
    registry entry (:data:`CONTROLLER_SPECS`) has it at the call, ``recorded`` for a recording.

    Args:
        run: a run's name (a controller's, or ``recorded``); an unknown one is returned as is.
    """
    spec = CONTROLLER_SPECS.get(run)
    return spec.display_name if spec is not None else RUN_NAMES.get(run, run)


def colour(run: str) -> str:
    """The colour of run ``run`` (grey for an unknown one)."""
    return COLOURS.get(run, "#333333")


def unit_of(key: str) -> str:
    """The unit of a measure or trace signal, ``–`` when it has none."""
    unit = METRIC_UNITS.get(key) or TRACE_UNITS.get(key) or "1"
    return "–" if unit == "1" else unit


def metric_label(key: str, *, unit: bool = True) -> str:
    """``force error RMS [N·m]`` for ``force_rms``: the words, then the unit."""
    words = METRIC_WORDS.get(key, key.replace("_", " "))
    return f"{words} [{unit_of(key)}]" if unit else words
