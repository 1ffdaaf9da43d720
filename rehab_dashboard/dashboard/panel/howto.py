"""The *How to read this* panel: what the 3D view, the plots, the summary card and the rule table
show, and what every measure and symbol means.

A folder of the sidebar, closed until opened. Its words for the measures and symbols are the
glossary's (:mod:`rehab_dashboard.core.glossary`), the same the summary card shows on hover and
``docs/parameters.md`` prints; the parameters explain themselves on their own fields.
"""

from __future__ import annotations

import html
from typing import Any

from rehab_dashboard.core.controllers import BASELINE, CONTROLLER_SPECS, CONTROLLERS
from rehab_dashboard.core.glossary import MEASURE_HELP, TERMS
from rehab_dashboard.reporting.style import FONT_PX

__all__ = ["HOWTO_SECTIONS", "add_howto", "howto_html"]

HOWTO_SECTIONS = (
    (
        "3D view",
        "Solid arm: the robot with the patient's limb strapped to it (skin colour; red during a "
        "spasm). Blue wire frame: where the exercise wants the arm (q_d). Orange stick: the arm "
        f"under {CONTROLLER_SPECS[CONTROLLERS[1]].prose}, when both controllers are shown. Arcs "
        "at the joints: the "
        "interaction torque F (size |F|; green on target, red too little, blue too much). Purple: "
        "the hand's path so far; grey: the path asked for. Drag to turn the view, scroll to zoom; "
        "Save 3D view as PNG keeps a picture.",
    ),
    (
        "Summary card",
        "The verdict on the iteration shown, in three lines. Safety first: the peak motor torque "
        "against the safety flag and the actuator limit, and whether a run diverged (red when a "
        "limit is passed). Then how well the patient is helped: how closely the interaction "
        "torque follows its target and the arm its path, beside the paper's figure of the same "
        f"measure. Last, the comparison with {CONTROLLER_SPECS[BASELINE].prose}. The table under "
        "it holds the "
        "numbers the lines quote; rest the pointer on a measure for its meaning.",
    ),
    (
        "Plots",
        "The iteration chosen in Session ▸ Iteration, over its 1 s: the interaction torque F with "
        "its target F_kd (dashed), the motor torque τ, the position error and the joint speed, "
        "for the joint chosen. The red dotted line is the playback time. Below them, every measure "
        "over the iterations; the red dotted line marks the iteration shown, a shaded band the "
        "spasm. Drag across a chart to zoom, double-click to reset; ⤓ PNG under a chart saves it.",
    ),
    (
        "Rule table",
        "How the fuzzy rules change the target after each iteration. " + TERMS["NB … PB"] + " A "
        "cell's colour is its label; μ is how strongly it fired after the iteration shown. To "
        "change a cell: click its button, then a label in Set.",
    ),
)
"""The panel's sections: (title, text)."""

_WORDS = (
    ("force_rms", "torque error RMS"),
    ("force_band", "torque error band"),
    ("position_rms", "position error RMS"),
    ("peak_torque", "peak |τ|"),
    ("saturation", "at actuator limit"),
    ("ttr", "TTR"),
    ("mean_force", "F̄"),
    ("energy", "E_k"),
    ("epsilon", "ε"),
    ("sparc", "SPARC"),
    ("ldlj", "LDLJ"),
)


def howto_html() -> str:
    """The panel's HTML."""
    style = f"font-size:{FONT_PX}px;line-height:1.4;color:#263238"
    parts = [
        f"<p style='margin:0 0 6px'><b>{html.escape(t)}.</b> {html.escape(x, quote=False)}</p>"
        for t, x in HOWTO_SECTIONS
    ]
    words = [(name, MEASURE_HELP[key]) for key, name in _WORDS]
    words += list(TERMS.items())
    rows = "".join(
        f"<dt style='font-weight:600;margin-top:3px'>{html.escape(name)}</dt>"
        f"<dd style='margin:0 0 0 10px'>{html.escape(text, quote=False)}</dd>"
        for name, text in words
    )
    return (
        f"<div id='rehab-howto' style='{style}'>{''.join(parts)}"
        f"<p style='margin:6px 0 0'><b>Words on screen.</b></p><dl style='margin:0'>{rows}</dl>"
        "<p style='margin:6px 0 0'>Every parameter explains itself: rest the pointer on its "
        "field.</p></div>"
    )


def add_howto(gui: Any) -> Any:
    """Add the panel, closed, as a folder of ``gui``'s current container; returns its HTML."""
    with gui.add_folder("How to read this", expand_by_default=False):
        return gui.add_html(howto_html())
