"""The Patient and Controller tabs: the widgets of the config keys.

Every number is a text field parsed on the server (see
:mod:`rehab_dashboard.dashboard.panel.bindings`). Every field of a config key is labelled and
explained on hover by the key's own words (:mod:`rehab_dashboard.core.config.texts`: what it means,
what raising it does, its unit, its allowed range and its key), the words ``--show-config`` and
``docs/parameters.md`` give it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import viser

from rehab_dashboard.core.config import LAWS, SCENARIOS, Config
from rehab_dashboard.core.controllers import CONTROLLER_NAMES, CONTROLLER_SPECS, CONTROLLERS
from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.dashboard.panel.bindings import (
    Bindings,
    Control,
    format_value,
    key_hint,
    key_label,
)
from rehab_dashboard.library.replay import RECORDED, is_recording

__all__ = [
    "SHOW_CONTROLLERS",
    "SHOW_OPTIONS",
    "Bindings",
    "Control",
    "Handle",
    "build_controller_tab",
    "build_patient_tab",
    "runs_shown",
]

Handle = Any


def _numbers(gui: viser.GuiApi, b: Bindings, config: Config, keys: Sequence[str]) -> None:
    for key in keys:
        b.simple(key, b.number(gui, key, config))


def _choice(gui: viser.GuiApi, key: str, options: Sequence[str], config: Config) -> Handle:
    """A dropdown of ``key`` labelled and explained by the key's words."""
    return gui.add_dropdown(
        key_label(key), options=tuple(options), initial_value=config.get(key), hint=key_hint(key)
    )


def _check(gui: viser.GuiApi, key: str, config: Config) -> Handle:
    """A checkbox of ``key`` labelled and explained by the key's words."""
    return gui.add_checkbox(key_label(key), initial_value=config.get(key), hint=key_hint(key))


# -- Patient ---------------------------------------------------------------------------------------
_LIMB = ("limb.stiffness", "limb.damping")
_DIRECT = ("limb.rom", "limb.effort")
_SPASM = ("limb.spasm_start", "limb.spasm_duration", "limb.spasm_gain")
_RECOVERY = ("limb.recovery", "limb.recovery_end")


def build_patient_tab(
    gui: viser.GuiApi, b: Bindings, config: Config, *, presets: Sequence[str] = SCENARIOS
) -> Handle:
    """The Patient tab's widgets; returns the preset dropdown (its callback is the caller's)."""
    preset = gui.add_dropdown(
        "Preset",
        options=tuple(presets),
        initial_value=config.scenario if config.scenario in presets else presets[0],
        hint="Load a named scenario: every setting of the Patient and Controller tabs at once.",
    )
    lp = config.limb
    use_r: Handle = gui.add_checkbox(
        "Set by recovery level",
        initial_value=lp.recovery is not None,
        hint="On: the recovery level r sets the range of motion (0.4 + 0.6 r) and the "
        "effort (r). Off: set those two directly.",
    )
    shown_r = config.with_overrides(
        {
            "limb.recovery": lp.recovery if lp.recovery is not None else 0.5,
            "limb.recovery_end": lp.recovery_end,
        }
    )
    r0, r1 = (b.number(gui, key, shown_r) for key in _RECOVERY)
    direct = [b.number(gui, key, config) for key in _DIRECT]

    def read_r() -> dict[str, Any]:
        on = use_r.value
        end = str(r1.value).strip()
        return {
            "limb.recovery": r0.value if on else None,
            "limb.recovery_end": (end or None) if on else None,
        }

    def write_r(cfg: Config) -> None:
        on = cfg.limb.recovery is not None
        use_r.value = on
        if on:
            r0.value = format_value(cfg.limb.recovery)
            r1.value = format_value(cfg.limb.recovery_end)
        _enable_recovery(on)

    def _enable_recovery(on: bool) -> None:
        r0.disabled = r1.disabled = not on
        for h in direct:
            h.disabled = on

    b.add([use_r, r0, r1], read_r, write_r)
    b.by_key["limb.recovery"] = r0
    b.by_key["limb.recovery_end"] = r1
    use_r.on_update(lambda _ev: _enable_recovery(use_r.value))
    for key, h in zip(_DIRECT, direct, strict=True):
        b.simple(key, h)
    _enable_recovery(use_r.value)
    _numbers(gui, b, config, _LIMB)

    with gui.add_folder("Spasm", expand_by_default=True):
        _numbers(gui, b, config, ("limb.spasm_iteration", *_SPASM))
    with gui.add_folder("Exercise", expand_by_default=False):
        b.simple("exercise.target", _choice(gui, "exercise.target", _TARGETS, config))
        _numbers(gui, b, config, ("exercise.amplitude",))
    return preset


# -- Controller ------------------------------------------------------------------------------------
_TARGETS = ("constant", "sinusoidal")
_GAINS = ("controller.kp", "controller.rho", "controller.md", "controller.cd", "controller.kd")
_SESSION = ("session.iterations", "session.seed")
_REPAIRS = (
    "controller.delta",
    "controller.sigma_max",
    "controller.lam",
    "controller.rho_ff",
    "controller.ff_max",
    "controller.stop_tol",
)
_ROBOT = ("robot.l1", "robot.l2", "robot.m1", "robot.m2", "robot.torque_max")
_NOISE = ("disturbance.amplitude", "sensing.encoder_noise")
_ORDERS = ("printed", "textbook")
_SAFETY = ("session.torque_limit",)

SHOW_OPTIONS = ("both", *CONTROLLER_NAMES.values())
"""What the plots and the 3D view show: every registered controller (``both``), or one, by its
label."""

SHOW_CONTROLLERS = {"both": CONTROLLERS, **{v: (n,) for n, v in CONTROLLER_NAMES.items()}}
"""The controllers each option of :data:`SHOW_OPTIONS` shows."""

_SHOW_HINT = (
    "Which controller the plots, the summary and the 3D view show: "
    + ", ".join(spec.description for spec in CONTROLLER_SPECS.values())
    + ", or both side by side."
)


def runs_shown(result: SessionResult | None, show: str) -> tuple[str, ...]:
    """The runs drawn: a recording's own (whatever *Show* says: it has no controllers), else
    the controllers *Show* picks (``both``, ``ILIC``, ``traditional``)."""
    if is_recording(result):
        return (RECORDED,)
    return SHOW_CONTROLLERS.get(show, SHOW_CONTROLLERS["both"])


def build_controller_tab(gui: viser.GuiApi, b: Bindings, config: Config) -> Handle:
    """The Controller tab's widgets; returns the 'Show' dropdown (a view setting, not config)."""
    shown = gui.add_dropdown(
        "Show",
        options=SHOW_OPTIONS,
        initial_value="both",
        hint=_SHOW_HINT,
    )
    b.simple("controller.law", _choice(gui, "controller.law", LAWS, config))
    _numbers(gui, b, config, _GAINS)
    b.simple("fuzzy.enabled", _check(gui, "fuzzy.enabled", config))
    _numbers(gui, b, config, _SESSION)
    with gui.add_folder("Repairs of the law", expand_by_default=False):
        _numbers(gui, b, config, _REPAIRS)
        b.simple("controller.order", _choice(gui, "controller.order", _ORDERS, config))
    with gui.add_folder("Robot and safety", expand_by_default=False):
        _numbers(gui, b, config, (*_ROBOT, *_SAFETY))
    with gui.add_folder("Disturbance and sensing", expand_by_default=False):
        _numbers(gui, b, config, _NOISE)
    return shown
