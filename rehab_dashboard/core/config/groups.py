"""The eight parameter groups of a session (design sections 3–13), each a frozen dataclass.

Each field carries its unit, default, allowed range and description (see
:mod:`~rehab_dashboard.core.config.fields`); a group validates itself when it is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from rehab_dashboard.core.config.fields import LABELS
from rehab_dashboard.core.config.fields import ParamGroup as _Group
from rehab_dashboard.core.config.fields import param as _p
from rehab_dashboard.core.config.fuzzy_system import parse_system

__all__ = [
    "DEFAULT_RULES",
    "FLOOR",
    "GROUPS",
    "I_FLOOR",
    "LAWS",
    "SYSTEM_MAX",
    "ControllerParams",
    "DisturbanceParams",
    "ExerciseParams",
    "FuzzyParams",
    "LimbParams",
    "RobotParams",
    "SensingParams",
    "SessionParams",
]

LAWS = ("printed", "boundary-layer", "sliding", "recommended")
"""The ladder of ILIC laws, from the law as printed to the recommended one (design section 7)."""


DEFAULT_RULES = (
    "NB NB NB NB NB NS NS NS NB NB NS ZE ZE ZE NS ZE PS PS PS ZE PS PB PB PB PS"
).split()


_HALF_WIDTH = math.sqrt(2.0 * math.log(2.0))
_IN_C = (-1.0, -0.5, 0.0, 0.5, 1.0)
_IN_S = (0.25 / _HALF_WIDTH,) * 5
_OUT_C = (-0.5, -0.25, 0.0, 0.25, 0.5)
_OUT_S = (0.125 / _HALF_WIDTH,) * 5
"""Default terms (design section 9): neighbours cross at μ = 0.5, σ = (spacing/2)/√(2 ln 2)."""


SYSTEM_MAX = 256 * 1024
"""The longest ``fuzzy.system`` text (a 9×9 system with 81 rules is about 6 KB)."""

FLOOR = 1e-6
"""The least value of a key that must be positive (a mass, a length, a scale): the model divides
by it, and a value nearer zero (5e-324, say) is not a physical one."""

I_FLOOR = 1e-6
"""The least link inertia I1, I2 (kg·m²): with I1, I2 > 0 the mass matrix M(q) of eq. 4 is positive
definite for every q, whatever lc1, lc2 (I2 = lc2 = 0 made it singular)."""


@dataclass(frozen=True)
class RobotParams(_Group):
    """The two-link robot of paper section 3 (eq. 4)."""

    _prefix = "robot"
    m1: float = _p(1.0, "kg", "mass of link 1", lo=FLOOR, hi=100.0)
    m2: float = _p(1.0, "kg", "mass of link 2", lo=FLOOR, hi=100.0)
    l1: float = _p(0.5, "m", "length of link 1", lo=FLOOR, hi=5.0)
    l2: float = _p(0.5, "m", "length of link 2", lo=FLOOR, hi=5.0)
    lc1: float = _p(0.2, "m", "distance of joint 1 to the centre of mass of link 1", lo=0.0, hi=5.0)
    lc2: float = _p(0.2, "m", "distance of joint 2 to the centre of mass of link 2", lo=0.0, hi=5.0)
    I1: float = _p(0.05, "kg·m²", "inertia of link 1 about its centre of mass", lo=I_FLOOR,
                   hi=100.0)  # fmt: skip
    I2: float = _p(0.05, "kg·m²", "inertia of link 2 about its centre of mass", lo=I_FLOOR,
                   hi=100.0)  # fmt: skip
    g: float = _p(9.81, "m/s²", "gravity (in the plane of motion: g·cos(gravity_tilt))", lo=0.0,
                  hi=30.0)  # fmt: skip
    gravity_tilt: float = _p(0.0, "rad", "tilt β of the plane of motion from vertical (π/2: "
                             "horizontal, no gravity in it)", lo=0.0, hi=math.pi / 2)  # fmt: skip
    torque_max: float | None = _p(
        None, "N·m", "actuator limit: |τ| per joint saturates here, learning held (none: off)",
        lo=FLOOR, hi=1e6, optional=True,
    )  # fmt: skip
    urdf: str = _p("", "", "URDF the values above were read from (a record; see urdf.py)")
    xacro_args: str = _p("", "", "arguments of a xacro robot.urdf: NAME:=VALUE, space-separated",
                         allowed="NAME:=VALUE pairs separated by spaces, or empty")  # fmt: skip
    joint_offsets: tuple[float, ...] = _p(
        (0.0, 0.0), "rad", "φ per joint: q = s·q_file + φ, from a robot file",
        lo=-math.pi, hi=math.pi,
    )  # fmt: skip
    joint_signs: tuple[float, ...] = _p(
        (1.0, 1.0), "1", "s per joint: +1 if the file's joint axis turns the model's way, else −1",
        choices=(-1.0, 1.0),
    )  # fmt: skip


@dataclass(frozen=True)
class LimbParams(_Group):
    """The impaired limb strapped to the robot (design section 4; not in the paper)."""

    _prefix = "limb"
    stiffness: float = _p(30.0, "N·m/rad", "limb stiffness K per joint", lo=0.0, hi=1e4)
    damping: float = _p(0.5, "N·m·s/rad", "limb damping B per joint", lo=0.0, hi=1e3)
    rom: float = _p(1.0, "1", "fraction of the range of motion the patient reaches", lo=0.0, hi=1.5)
    effort: float = _p(1.0, "1", "voluntary effort relative to the nominal target", lo=0.0, hi=2.0)
    recovery: float | None = _p(
        None, "1", "recovery level r: sets rom = 0.4 + 0.6 r, effort = r", lo=0.0, hi=1.0,
        optional=True,
    )  # fmt: skip
    recovery_end: float | None = _p(
        None, "1", "r at the last iteration (r runs linearly from recovery)", lo=0.0, hi=1.0,
        optional=True,
    )  # fmt: skip
    spasm_iteration: int = _p(0, "1", "iteration with a spasm (0: none)", lo=0, hi=10000)
    spasm_start: float = _p(0.3, "s", "start of the spasm window", lo=0.0, hi=1.0)
    spasm_duration: float = _p(0.4, "s", "length of the spasm window", lo=0.0, hi=1.0)
    spasm_gain: float = _p(3.0, "1", "stiffness multiplier at the height of the spasm", lo=0.0,
                           hi=50.0)  # fmt: skip
    rest1: float = _p(0.0, "rad", "rest posture q_c of joint 1 (q_h = q_c + rom·(q_d − q_c))",
                      lo=-math.pi, hi=math.pi)  # fmt: skip
    rest2: float = _p(0.0, "rad", "rest posture q_c of joint 2", lo=-math.pi, hi=math.pi)


@dataclass(frozen=True)
class ExerciseParams(_Group):
    """The periodic exercise: q_d = [sin 2πt, cos 2πt] and the target interaction torque."""

    _prefix = "exercise"
    target: str = _p("sinusoidal", "", "target profile F_0d", choices=("constant", "sinusoidal"))
    amplitude: float = _p(1.0, "N·m", "nominal target amplitude", lo=FLOOR, hi=50.0)
    initial_state: tuple[float, ...] = _p(
        (0.0, 2 * math.pi, 1.0, 0.0),
        "rad, rad/s",
        "S(0) = [q1, q̇1, q2, q̇2] at every iteration",
        lo=-1000.0,
        hi=1000.0,
    )


@dataclass(frozen=True)
class ControllerParams(_Group):
    """ILIC (paper eqs. 5–6, with the design's repairs) and the impedance model (eqs. 1, 3)."""

    _prefix = "controller"
    law: str = _p("recommended", "", "ILIC law on the repair ladder", choices=LAWS)
    kp: float = _p(10.0, "1/s²", "K_P = kp·I (eq. 5)", lo=0.0, hi=1e4)
    rho: float = _p(10.0, "1", "learning gain ρ of σ̂ (eq. 6)", lo=0.0, hi=1e4)
    md: float = _p(1.0, "1", "impedance coefficient M_d (on X, printed order)", lo=0.0, hi=1e3)
    cd: float = _p(1.0, "s", "impedance coefficient C_d (on Ẋ)", lo=0.0, hi=1e3)
    kd: float = _p(0.5, "s²", "impedance coefficient K_d (on Ẍ, printed order)", lo=FLOOR,
                   hi=1e3)  # fmt: skip
    order: str = _p("printed", "", "impedance coefficient order", choices=("printed", "textbook"))
    delta: float = _p(10.0, "mixed (eq. 3)", "boundary layer δ of φ(s) = sat(s/δ) (R1)",
                      lo=FLOOR, hi=1e4)  # fmt: skip
    sigma_max: float = _p(50.0, "mixed (eq. 3)", "projection bound of σ̂ (R2)", lo=0.0, hi=1e6)
    lam: float = _p(40.0, "1/s", "sliding variable s = ẇ + λw (R3)", lo=0.0, hi=1e4)
    rho_ff: float = _p(2.0, "1", "learning gain of the feedforward ς̂ (R4)", lo=0.0, hi=1e3)
    ff_max: float = _p(100.0, "1/s²", "bound of the feedforward ς̂ (R4)", lo=0.0, hi=1e6)
    stop_tol: float = _p(0.0, "N·m", "freeze learning below this RMS force error (0: off)",
                         lo=0.0, hi=100.0)  # fmt: skip


@dataclass(frozen=True)
class FuzzyParams(_Group):
    """The fuzzy recovery evaluator (paper section 2.1)."""

    _prefix = "fuzzy"
    enabled: bool = _p(False, "", "adapt the target amplitude between iterations")
    rules: tuple[str, ...] = _p(tuple(DEFAULT_RULES), "", "25 labels, rows ΔTTR, columns ΔF̄",
                                choices=LABELS)  # fmt: skip
    force_normalised: bool = _p(True, "", "use F̄ / target amplitude (else the paper's raw F̄)")
    ttr_scale: float = _p(0.05, "1", "ΔTTR giving x_T = 1", lo=FLOOR, hi=10.0)
    force_scale: float = _p(0.2, "1", "relative ΔF̄ giving x_F = 1", lo=FLOOR, hi=10.0)
    min_scale: float = _p(0.5, "1", "lowest target amplitude / nominal", lo=0.0, hi=1.0)
    max_scale: float = _p(1.5, "1", "highest target amplitude / nominal", lo=1.0, hi=10.0)
    ttr_centres: tuple[float, ...] = _p(_IN_C, "1", "centres c of the ΔTTR terms NB → PB", lo=-1.0,
                                        hi=1.0)  # fmt: skip
    ttr_sigmas: tuple[float, ...] = _p(_IN_S, "1", "widths σ of the ΔTTR terms NB → PB", lo=FLOOR,
                                       hi=10.0)  # fmt: skip
    force_centres: tuple[float, ...] = _p(_IN_C, "1", "centres c of the ΔF̄ terms NB → PB", lo=-1.0,
                                          hi=1.0)  # fmt: skip
    force_sigmas: tuple[float, ...] = _p(_IN_S, "1", "widths σ of the ΔF̄ terms NB → PB", lo=FLOOR,
                                         hi=10.0)  # fmt: skip
    output_centres: tuple[float, ...] = _p(_OUT_C, "1", "centres c of the Δε terms NB → PB",
                                           lo=-0.5, hi=0.5)  # fmt: skip
    output_sigmas: tuple[float, ...] = _p(_OUT_S, "1", "widths σ of the Δε terms NB → PB", lo=FLOOR,
                                          hi=10.0)  # fmt: skip
    fis: str = _p("", "", ".fis file the terms and rules were read from (a record; see fis.py)")
    system: str = _p(
        "", "", "a system other than the 5×5 above, as JSON (empty: the rules and terms above)",
        max_length=SYSTEM_MAX,
        allowed="a fuzzy system (JSON, as an imported .fis sets it), or empty",
    )  # fmt: skip

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.system:
            parse_system(self.system)  # refuses a bad system in one line


@dataclass(frozen=True)
class SensingParams(_Group):
    """Force and position sensing (design section 5)."""

    _prefix = "sensing"
    filter_tau: float = _p(0.02, "s", "time constant of the dirty derivative of F", lo=1e-4,
                           hi=1.0)  # fmt: skip
    encoder_noise: float = _p(0.0, "rad", "std of encoder noise on q", lo=0.0, hi=1.0)
    filter_start: str = _p(
        "slope", "", "F_f(0): F(0) − τ_f Ḟ_kd(0) (slope) or F(0) (measured)",
        choices=("slope", "measured"),
    )  # fmt: skip


@dataclass(frozen=True)
class DisturbanceParams(_Group):
    """τ_d = d_m·[sin t, cos t], d_m ~ U[-1, 1] per control step (paper section 3)."""

    _prefix = "disturbance"
    amplitude: float = _p(1.0, "N·m", "scale of τ_d (0: off)", lo=0.0, hi=1e3)


@dataclass(frozen=True)
class SessionParams(_Group):
    """A session: N iterations (repetitions) of one period T = 1 s each."""

    _prefix = "session"
    iterations: int = _p(8, "1", "number of iterations N", lo=1, hi=1000)
    seed: int = _p(0, "1", "seed of the disturbance and noise draws", lo=0, hi=2**32 - 1)
    dt: float = _p(0.001, "s", "control period (zero-order hold)", lo=1e-4, hi=0.01)
    integrator: str = _p("rk4", "", "plant integrator", choices=("rk4", "semi-implicit-euler"))
    substeps: int = _p(1, "1", "integrator sub-steps per control step", lo=1, hi=100)
    torque_limit: float = _p(200.0, "N·m", "safety flag on |τ| (reported, not enforced)",
                             lo=FLOOR, hi=1e6)  # fmt: skip


GROUPS: dict[str, Any] = {
    "robot": RobotParams,
    "limb": LimbParams,
    "exercise": ExerciseParams,
    "controller": ControllerParams,
    "fuzzy": FuzzyParams,
    "sensing": SensingParams,
    "disturbance": DisturbanceParams,
    "session": SessionParams,
}
