"""The Patient and Controller tabs: the widgets of the config keys.

Every number is a text field parsed on the server (see
:mod:`rehab_dashboard.dashboard.panel.bindings`); its hint names the key and its allowed range,
which are the config's own.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import viser

from rehab_dashboard.core.config import LAWS, SCENARIOS, Config
from rehab_dashboard.dashboard.panel.bindings import (
    Bindings,
    Control,
    NumberSpec,
    add_number,
    format_value,
)

__all__ = [
    "SHOW_CONTROLLERS",
    "SHOW_OPTIONS",
    "Bindings",
    "Control",
    "Handle",
    "build_controller_tab",
    "build_patient_tab",
]

Handle = Any


def _numbers(gui: viser.GuiApi, b: Bindings, config: Config, specs: Sequence[NumberSpec]) -> None:
    for spec in specs:
        b.simple(spec.key, add_number(gui, spec, config))


# -- Patient ---------------------------------------------------------------------------------------
_LIMB = (
    NumberSpec(
        "limb.stiffness",
        "Limb stiffness K [N·m/rad]",
        "how stiff the patient's joints are (K per joint)",
    ),
    NumberSpec("limb.damping", "Limb damping B [N·m·s/rad]", "B per joint"),
)
_DIRECT = (
    NumberSpec(
        "limb.rom", "Range of motion", "fraction of the exercise's range the patient reaches"
    ),
    NumberSpec("limb.effort", "Voluntary effort", "the patient's own push, relative to the target"),
)
_SPASM = (
    NumberSpec("limb.spasm_start", "Spasm start [s]", "within the 1 s period"),
    NumberSpec("limb.spasm_duration", "Spasm duration [s]", "the window ends within the period"),
    NumberSpec(
        "limb.spasm_gain", "Spasm gain [×K]", "stiffness multiplier at the height of the spasm"
    ),
)
_EXERCISE = (
    NumberSpec(
        "exercise.amplitude",
        "Target amplitude [N·m]",
        "nominal interaction torque the therapist asks for",
    ),
)


_RECOVERY = (
    NumberSpec(
        "limb.recovery", "Recovery level r", "r sets range of motion 0.4 + 0.6 r and effort r"
    ),
    NumberSpec(
        "limb.recovery_end",
        "Recovery at last iteration",
        "r runs linearly from the recovery level to this value (empty: constant r)",
    ),
)


def build_patient_tab(
    gui: viser.GuiApi, b: Bindings, config: Config, *, presets: Sequence[str] = SCENARIOS
) -> Handle:
    """The Patient tab's widgets; returns the preset dropdown (its callback is the caller's)."""
    preset = gui.add_dropdown(
        "Preset",
        options=tuple(presets),
        initial_value=config.scenario if config.scenario in presets else presets[0],
        hint="load a named scenario (every setting)",
    )
    lp = config.limb
    use_r: Handle = gui.add_checkbox(
        "Set by recovery level",
        initial_value=lp.recovery is not None,
        hint="r sets range of motion 0.4 + 0.6 r and effort r",
    )
    shown_r = config.with_overrides(
        {
            "limb.recovery": lp.recovery if lp.recovery is not None else 0.5,
            "limb.recovery_end": lp.recovery_end,
        }
    )
    r0, r1 = (add_number(gui, spec, shown_r) for spec in _RECOVERY)
    direct = [add_number(gui, spec, config) for spec in _DIRECT]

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
    for spec, h in zip(_DIRECT, direct, strict=True):
        b.simple(spec.key, h)
    _enable_recovery(use_r.value)
    _numbers(gui, b, config, _LIMB)

    with gui.add_folder("Spasm", expand_by_default=True):
        b.simple(
            "limb.spasm_iteration",
            add_number(
                gui,
                NumberSpec(
                    "limb.spasm_iteration",
                    "Spasm in iteration (0: none)",
                    "the iteration whose limb stiffens; at most the number of iterations",
                ),
                config,
            ),
        )
        _numbers(gui, b, config, _SPASM)
    with gui.add_folder("Exercise", expand_by_default=False):
        b.simple(
            "exercise.target",
            gui.add_dropdown(
                "Target profile",
                options=("constant", "sinusoidal"),
                initial_value=config.exercise.target,
                hint="the target interaction torque F_0d over a period",
            ),
        )
        _numbers(gui, b, config, _EXERCISE)
    return preset


# -- Controller ------------------------------------------------------------------------------------
_GAINS = (
    NumberSpec("controller.kp", "K_P [1/s²]", "proportional gain K_P = kp·I (eq. 5)"),
    NumberSpec("controller.rho", "ρ (learning gain)", "learning gain of σ̂ (eq. 6)"),
    NumberSpec("controller.md", "M_d", "impedance coefficient on X"),
    NumberSpec("controller.cd", "C_d [s]", "impedance coefficient on Ẋ"),
    NumberSpec("controller.kd", "K_d [s²]", "impedance coefficient on Ẍ; > 0"),
)
_SESSION = (
    NumberSpec("session.iterations", "Iterations N", "repetitions of the exercise"),
    NumberSpec("session.seed", "Seed", "seed of the disturbance draws"),
)
_REPAIRS = (
    NumberSpec("controller.delta", "δ boundary layer (R1)"),
    NumberSpec("controller.sigma_max", "σ_max projection (R2)"),
    NumberSpec("controller.lam", "λ sliding [1/s] (R3)"),
    NumberSpec("controller.rho_ff", "ρ_ff feedforward (R4)"),
    NumberSpec("controller.ff_max", "ς_max feedforward bound (R4)"),
    NumberSpec(
        "controller.stop_tol",
        "Learning stop [N·m]",
        "freeze learning below this RMS force error (0: off)",
    ),
)
_ROBOT = (
    NumberSpec("robot.l1", "Link 1 length l1 [m]"),
    NumberSpec("robot.l2", "Link 2 length l2 [m]"),
    NumberSpec("robot.m1", "Link 1 mass m1 [kg]"),
    NumberSpec("robot.m2", "Link 2 mass m2 [kg]"),
)
_NOISE = (
    NumberSpec("disturbance.amplitude", "Disturbance τ_d [N·m]"),
    NumberSpec("sensing.encoder_noise", "Encoder noise [rad]"),
)

SHOW_OPTIONS = ("both", "ILIC", "traditional")
"""What the plots and the 3D view show."""

SHOW_CONTROLLERS = {"both": ("ilic", "impedance"), "ILIC": ("ilic",), "traditional": ("impedance",)}


def build_controller_tab(gui: viser.GuiApi, b: Bindings, config: Config) -> Handle:
    """The Controller tab's widgets; returns the 'Show' dropdown (a view setting, not config)."""
    shown = gui.add_dropdown(
        "Show",
        options=SHOW_OPTIONS,
        initial_value="both",
        hint="which controller the plots and the 3D arm show",
    )
    b.simple(
        "controller.law",
        gui.add_dropdown(
            "ILIC law",
            options=LAWS,
            initial_value=config.controller.law,
            hint="printed: as in the paper; each step adds a repair (R1–R4)",
        ),
    )
    _numbers(gui, b, config, _GAINS)
    b.simple(
        "fuzzy.enabled",
        gui.add_checkbox(
            "Fuzzy adaptation",
            initial_value=config.fuzzy.enabled,
            hint="let the fuzzy rules rescale the target between iterations",
        ),
    )
    _numbers(gui, b, config, _SESSION)
    with gui.add_folder("Repairs of the law", expand_by_default=False):
        _numbers(gui, b, config, _REPAIRS)
        b.simple(
            "controller.order",
            gui.add_dropdown(
                "Impedance order",
                options=("printed", "textbook"),
                initial_value=config.controller.order,
            ),
        )
    with gui.add_folder("Robot", expand_by_default=False):
        _numbers(gui, b, config, _ROBOT)
    with gui.add_folder("Disturbance and sensing", expand_by_default=False):
        _numbers(gui, b, config, _NOISE)
    return shown
