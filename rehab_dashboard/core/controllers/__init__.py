"""The controllers, one module each, described in one place (:data:`CONTROLLER_SPECS`).

Every controller is a compiled function that, given the measured impedance error and the robot
model at one control sample, returns the joint torque τ (and, for ILIC, the updated learning
memory). The simulation kernel calls the one whose :attr:`ControllerSpec.code` it is given, at
every 1 ms sample; its parameters travel as the named record :class:`Gains`
(:func:`controller_gains`).

- :mod:`.ilic`: iterative learning impedance control, paper eqs. 5–6 with the design's repairs.
- :mod:`.impedance`: traditional model-based impedance control, paper eq. 1 (the baseline).

Both pass their command through the actuator limit ``robot.torque_max`` (not in the paper): τ_j is
clipped to ±τ_max per joint (:func:`~.limit.saturate`), and ILIC's learning terms of a joint that
saturates at a sample do not grow at that sample (conditional integration, anti-windup).

The registry is the one source of what the rest of the package says and does per controller: its
labels, its colour, whether it learns (ε, the fuzzy adaptation, the recovery path), which one is
the baseline the others are compared against, and the default order (:data:`CONTROLLERS`). No
module outside this package, the kernel and the paper's reproduction names a controller
(tests/test_controller_contract.py reads their source). Adding a controller: a module with its
compiled torque, one :class:`ControllerSpec` in :data:`CONTROLLER_SPECS`, and its branch in the
kernel (:func:`~rehab_dashboard.core.kernel.run_trial`).

This module loads no compiled code (numba loads with the kernel), so commands and the dashboard
read the registry at start for nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

from rehab_dashboard.core.config import LAWS, ConfigError, ControllerParams

if TYPE_CHECKING:
    from rehab_dashboard.core.controllers.limit import saturate

__all__ = [
    "BASELINE",
    "CONTROLLERS",
    "CONTROLLER_NAMES",
    "CONTROLLER_SPECS",
    "ILIC",
    "IMPEDANCE",
    "LEARNER",
    "ControllerSpec",
    "Gains",
    "controller_code",
    "controller_gains",
    "controller_spec",
    "learns",
    "registry",
    "saturate",
]


@dataclass(frozen=True)
class ControllerSpec:
    """Everything the package knows of one controller, in one place."""

    name: str
    """The key of the controller in results, files and commands (``ilic``)."""
    display_name: str
    """What a person reads (``ILIC``)."""
    colour: str
    """Its line colour in figures (CSS colour)."""
    code: int
    """The kernel's code of the controller (:func:`~rehab_dashboard.core.kernel.run_trial`)."""
    learns: bool
    """Whether it keeps a learning memory from one iteration to the next and is adapted between
    them (the target scale ε and the fuzzy rules of paper eqs. 14–15 act on it)."""
    baseline: bool
    """Whether it is the one the others are compared against (exactly one is)."""
    prose: str
    """How a sentence names it (``traditional control``: "Against traditional control: ...")."""
    description: str
    """How a help text introduces it (``traditional impedance control``); capitalised, it titles
    a report's figures of a controller that does not learn."""
    heading: str
    """The heading of its table in ``simulate``'s output; ``{law}`` stands for
    ``controller.law``."""
    parameters: tuple[str, ...]
    """The config keys its law reads."""
    equations: str
    """The paper's equations it implements."""


_IMPEDANCE_KEYS = ("controller.md", "controller.cd", "controller.kd", "controller.order")
_ILIC_KEYS = (
    "controller.law", "controller.kp", "controller.rho", *_IMPEDANCE_KEYS, "controller.delta",
    "controller.sigma_max", "controller.lam", "controller.rho_ff", "controller.ff_max",
    "controller.stop_tol", "robot.torque_max",
)  # fmt: skip


def registry(*specs: ControllerSpec) -> dict[str, ControllerSpec]:
    """The registry of ``specs``, by name, in their order, once it is consistent: names and kernel
    codes distinct, exactly one baseline, at least one controller that learns (a session's
    adaptation and report read the first, :data:`LEARNER`). The controllers of design section 7.

    Args:
        specs: the controllers' descriptors, in the default order (results, figures, tables,
            commands).

    Raises:
        ValueError: naming the descriptor and the rule it breaks.
    """
    out: dict[str, ControllerSpec] = {}
    codes: set[int] = set()
    for spec in specs:
        if spec.name in out or spec.code in codes:
            raise ValueError(f"controller {spec.name!r}: its name or code {spec.code} is taken")
        out[spec.name] = spec
        codes.add(spec.code)
    baselines = [s.name for s in specs if s.baseline]
    if len(baselines) != 1:
        raise ValueError(f"controllers: exactly one baseline is needed, not {baselines}")
    if not any(s.learns for s in specs):
        raise ValueError("controllers: at least one must learn")
    return out


CONTROLLER_SPECS: dict[str, ControllerSpec] = registry(
    ControllerSpec(
        name="ilic",
        display_name="ILIC",
        colour="#1f77b4",
        code=0,
        learns=True,
        baseline=False,
        prose="ILIC",
        description="ILIC (the learning controller)",
        heading="ILIC ({law} law)",
        parameters=_ILIC_KEYS,
        equations="eqs. 5–6, 14–15 with the repairs R1–R4 of design section 7",
    ),
    ControllerSpec(
        name="impedance",
        display_name="traditional",
        colour="#ff7f0e",
        code=1,
        learns=False,
        baseline=True,
        prose="traditional control",
        description="traditional impedance control",
        heading="traditional impedance",
        parameters=(*_IMPEDANCE_KEYS, "robot.torque_max"),
        equations="eq. 1",
    ),
)
"""The controllers, in the default order (which is also the order of their kernel codes)."""

CONTROLLERS = tuple(CONTROLLER_SPECS)
"""Names of the controllers, in the default order: of a session's runs, figures, tables, the
summary card's columns and the commands' choices."""
CONTROLLER_NAMES = {name: spec.display_name for name, spec in CONTROLLER_SPECS.items()}
"""What a person reads for each controller."""
BASELINE = next(name for name, spec in CONTROLLER_SPECS.items() if spec.baseline)
"""The controller the others are compared against (the verdict's comparison, paper eq. 1)."""
LEARNER = next(name for name, spec in CONTROLLER_SPECS.items() if spec.learns)
"""The first controller that learns: the run a session's headline, recovery path and rule
surface read when there is no recording."""
ILIC = CONTROLLER_SPECS["ilic"].code
"""The kernel's code of ILIC."""
IMPEDANCE = CONTROLLER_SPECS["impedance"].code
"""The kernel's code of the traditional impedance controller."""


def learns(name: str) -> bool:
    """Whether run ``name`` is of a controller that learns (has ε and the fuzzy adaptation); a
    recorded run or an unknown name does not (the learning law of design section 7).

    Args:
        name: a run's name (a controller's, or ``recorded``).
    """
    spec = CONTROLLER_SPECS.get(name)
    return spec is not None and spec.learns


def __getattr__(name: str) -> object:
    """:func:`~.limit.saturate` on first use, so that reading the registry loads no numba."""
    if name == "saturate":
        from rehab_dashboard.core.controllers.limit import saturate

        return saturate
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class Gains(NamedTuple):
    """The controller's parameters as the compiled code reads them (:func:`controller_gains`)."""

    kp: float
    """K_P = kp·I (eq. 5) [1/s²]."""
    rho: float
    """Learning gain ρ of σ̂ (eq. 6) [1]."""
    a_x: float
    """Impedance coefficient on X: M_d in the printed order, K_d in the textbook order."""
    cd: float
    """Impedance coefficient C_d on Ẋ [s]."""
    b_xdd: float
    """Impedance coefficient on Ẍ: K_d in the printed order, M_d in the textbook order."""
    boundary_layer: bool
    """φ = sat(s/δ) instead of sgn(s) (R1)."""
    delta: float
    """Boundary layer δ [mixed (eq. 3)]."""
    sigma_max: float
    """Projection bound of σ̂ (R2; inf: none) [mixed (eq. 3)]."""
    lam: float
    """λ of the sliding variable s = ẇ + λw (R3; 0: s = ẇ) [1/s]."""
    rho_ff: float
    """Learning gain of the feedforward ς̂ (R4) [1]."""
    ff_max: float
    """Bound of ς̂ (R4) [1/s²]."""
    feedforward: bool
    """Whether the feedforward ς̂ is learnt and used (R4)."""


def controller_spec(name: str) -> ControllerSpec:
    """The descriptor of the controller ``name``; an unknown name raises :class:`ConfigError`.

    Design section 7.
    """
    spec = CONTROLLER_SPECS.get(name)
    if spec is None:
        raise ConfigError(f"controller: {name!r} is not known; known: {', '.join(CONTROLLERS)}")
    return spec


def controller_code(name: str) -> int:
    """The kernel's code of the controller ``name`` (one of :data:`CONTROLLERS`).

    Design section 7.
    """
    return controller_spec(name).code


def controller_gains(p: ControllerParams) -> Gains:
    """The kernel's parameters of the controller group ``p``, with the law's repairs switched on
    or off.

    The ladder :data:`~rehab_dashboard.core.config.LAWS` of design section 7: ``printed``
    (φ = sgn, s = ẇ, σ̂ unbounded, no ς̂), ``boundary-layer`` (R1 φ = sat(s/δ) and
    R2 σ̂ ≤ σ_max), ``sliding`` (+ R3 s = ẇ + λw) and ``recommended`` (+ R4 the time-indexed
    feedforward ς̂).

    The impedance coefficients are in the printed order by default (M_d on X, K_d on Ẍ); the
    textbook order swaps M_d and K_d.
    """
    rung = LAWS.index(p.law)
    a_x, b_xdd = (p.md, p.kd) if p.order == "printed" else (p.kd, p.md)
    return Gains(
        kp=float(p.kp),
        rho=float(p.rho),
        a_x=float(a_x),
        cd=float(p.cd),
        b_xdd=float(b_xdd),
        boundary_layer=rung >= 1,
        delta=float(p.delta),
        sigma_max=float(p.sigma_max) if rung >= 1 else math.inf,
        lam=float(p.lam) if rung >= 2 else 0.0,
        rho_ff=float(p.rho_ff),
        ff_max=float(p.ff_max),
        feedforward=rung >= 3,
    )
