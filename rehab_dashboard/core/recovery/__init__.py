"""The fuzzy recovery evaluator of paper section 2.1 (design section 9).

After every iteration the change in the trajectory tracking ratio ΔTTR and the relative change in
the mean interaction force ΔF̄ are normalised to ``x_T, x_F ∈ [-1, 1]`` (:func:`normalise_inputs`)
and a Mamdani system turns them into the relative change of the target force amplitude
``Δε ∈ [-0.5, 0.5]`` (:func:`evaluate`).

* Five Gaussian terms NB NS ZE PS PB per variable, built with :func:`skfuzzy.gaussmf`: inputs
  centred at -1, -0.5, 0, 0.5, 1 on [-1, 1], output at -0.5, -0.25, 0, 0.25, 0.5 on [-0.5, 0.5];
  ``sigma = (spacing / 2) / sqrt(2 ln 2)`` so neighbouring terms cross at μ = 0.5.
* AND = min, implication = min, aggregation = max, centroid defuzzification.
* The rule table has rows ΔTTR (x_T) and columns ΔF̄ (x_F), both NB → PB. Table 1, which should
  hold it, is missing from the paper; the default is the design's (:data:`DEFAULT_RULES`).

scikit-fuzzy's ``skfuzzy.control`` is the reference (:func:`evaluate_reference`). It is slow
(milliseconds per point), so :func:`evaluate` re-implements the same arithmetic, vectorised:

1. the universes are sampled (:data:`INPUT_UNIVERSE`, 2001 points, step 0.001;
   :data:`OUTPUT_UNIVERSE`, 1001 points, step 0.001) and every term is ``gaussmf`` on those
   samples; the reference is built on the very same arrays;
2. an input's membership is the linear interpolation of the sampled term (as
   ``skfuzzy.interp_membership`` does; it differs from the exact Gaussian by < 3e-6);
3. each output term is clipped at its firing strength; skfuzzy adds to the output universe the
   points where a sampled term crosses its clipping level (two per term at most), takes the max
   of the clipped terms on that refined universe and computes the centroid of the piecewise-linear
   curve through those samples exactly. Here the centroid over the base universe is a dot product
   and the crossing points are inserted as exact corrections on the segments that hold them.

The two agree to rounding error (measured ≤ 2e-14), far inside the 1e-6 the tests demand. The
compiled centroid loop shares a control surface's points among the cores in fixed parts, each
point computed alone, so the surface is the same to the bit on every run
(``benchmarks/bench_core.py`` times it).

Any other two-input, one-output Mamdani or Sugeno system (a MATLAB .fis; the config's
``fuzzy.system``) runs through :func:`evaluate_system`, which hands the design's shape to
:func:`evaluate` (so its results stay the same to the bit) and every other system to the general
compiled evaluator (:mod:`~rehab_dashboard.core.recovery.general`).

The package holds :mod:`~rehab_dashboard.core.recovery.terms` (the terms, universes and rule
codes), :mod:`~rehab_dashboard.core.recovery.centroid` (the compiled centroid),
:mod:`~rehab_dashboard.core.recovery.reference` (the ``skfuzzy.control`` reference),
:mod:`~rehab_dashboard.core.recovery.membership` (MATLAB's membership functions, compiled),
:mod:`~rehab_dashboard.core.recovery.general` (the general evaluator) and
:mod:`~rehab_dashboard.core.recovery.systems` (the design's system as a general one); this module
evaluates. It is the only package that imports scikit-fuzzy.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from skfuzzy import gaussmf

from rehab_dashboard.core.config import ConfigError, FuzzyParams
from rehab_dashboard.core.config.fuzzy_system import FuzzySystem
from rehab_dashboard.core.recovery.centroid import defuzzify as _defuzzify
from rehab_dashboard.core.recovery.general import DEFAULT_SAMPLES, clip_inputs, evaluate_general
from rehab_dashboard.core.recovery.reference import evaluate_reference
from rehab_dashboard.core.recovery.systems import design_form, design_system, system_of
from rehab_dashboard.core.recovery.terms import (
    DEFAULT_RULES,
    DEFAULT_TERMS,
    INPUT_CENTRES,
    INPUT_SIGMA,
    INPUT_UNIVERSE,
    LABELS,
    OUTPUT_CENTRES,
    OUTPUT_SIGMA,
    OUTPUT_UNIVERSE,
    Terms,
    fuzzy_terms,
    validate_rules,
)
from rehab_dashboard.core.recovery.terms import cuts as _cuts
from rehab_dashboard.core.recovery.terms import grid_cuts as _grid_cuts
from rehab_dashboard.core.recovery.terms import input_memberships as _input_memberships
from rehab_dashboard.core.recovery.terms import inputs as _inputs
from rehab_dashboard.core.recovery.terms import rule_codes as _rule_codes
from rehab_dashboard.core.recovery.terms import sampled_system as _sampled_system

__all__ = [
    "DEFAULT_RULES",
    "DEFAULT_SAMPLES",
    "DEFAULT_TERMS",
    "INPUT_CENTRES",
    "INPUT_SIGMA",
    "INPUT_UNIVERSE",
    "LABELS",
    "OUTPUT_CENTRES",
    "OUTPUT_SIGMA",
    "OUTPUT_UNIVERSE",
    "FuzzySystem",
    "Terms",
    "control_surface",
    "delta_epsilon",
    "design_form",
    "design_system",
    "evaluate",
    "evaluate_params",
    "evaluate_reference",
    "evaluate_system",
    "firing_strengths",
    "fuzzy_terms",
    "label_strengths",
    "membership_curves",
    "normalise_inputs",
    "system_of",
    "system_surface",
    "validate_rules",
]


def evaluate(
    x_t: ArrayLike, x_f: ArrayLike, rules: Any = DEFAULT_RULES, *, terms: Any = None
) -> Any:
    """Δε ∈ [-0.5, 0.5] for normalised inputs ``x_t`` = x_T (ΔTTR) and ``x_f`` = x_F (ΔF̄), paper
    section 2.1.

    Mamdani inference (AND = min, implication = min, aggregation = max, centroid) with the rule
    table ``rules`` (rows x_T, columns x_F; see :func:`validate_rules`). Inputs broadcast against
    each other and are clipped to [-1, 1]; NaN raises ``ValueError``. Returns a float for scalar
    inputs, else an array of the broadcast shape. ``terms`` are the membership terms
    (:class:`Terms` or a config's ``fuzzy`` group; None: the design's). Agrees with
    :func:`evaluate_reference` (``skfuzzy.control``) to rounding error (≤ 2e-14 measured).

    Design section 9.
    """
    codes = _rule_codes(rules)
    system = _sampled_system(fuzzy_terms(terms))
    xt, xf, shape = _inputs(x_t, x_f)
    mu_t, mu_f = _input_memberships(xt, system.ttr), _input_memberships(xf, system.force)
    firing = np.minimum(mu_t[:, :, None], mu_f[:, None, :]).reshape(xt.shape[0], 25)
    z = _defuzzify(_cuts(firing, codes), system)
    if shape == ():
        return float(z[0])
    return z.reshape(shape)


delta_epsilon = evaluate
"""Alias of :func:`evaluate`: the relative change Δε of the target amplitude, in [-0.5, 0.5]."""


def firing_strengths(x_t: float, x_f: float, *, terms: Any = None) -> NDArray[np.float64]:
    """(5, 5) firing strength min(μ_row(x_T), μ_col(x_F)) of every rule cell (rows x_T), for the
    scalar inputs ``x_t``, ``x_f`` in [-1, 1] and the membership ``terms`` (as for
    :func:`evaluate`).

    The strengths do not depend on the labels the cells conclude; see :func:`label_strengths`.

    Design section 9.
    """
    xt, xf, shape = _inputs(x_t, x_f)
    if shape != ():
        raise ValueError("firing_strengths takes scalar inputs")
    system = _sampled_system(fuzzy_terms(terms))
    mu_t, mu_f = _input_memberships(xt, system.ttr)[0], _input_memberships(xf, system.force)[0]
    strengths: NDArray[np.float64] = np.minimum(mu_t[:, None], mu_f[None, :])
    return strengths


def label_strengths(
    x_t: float, x_f: float, rules: Any = DEFAULT_RULES, *, terms: Any = None
) -> NDArray[np.float64]:
    """(5,) level at which each output term NB → PB is clipped: the max over its rule cells, for
    the scalar inputs ``x_t``, ``x_f``, the rule table ``rules`` and the ``terms`` (as for
    :func:`evaluate`).

    Design section 9.
    """
    codes = _rule_codes(rules)
    firing = firing_strengths(x_t, x_f, terms=terms).reshape(1, 25)
    levels: NDArray[np.float64] = _cuts(firing, codes)[0]
    return levels


def control_surface(
    n: int = 101, rules: Any = DEFAULT_RULES, *, terms: Any = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The control surface of the rule table ``rules`` with the ``terms`` (as for :func:`evaluate`)
    on an ``n`` × ``n`` grid of [-1, 1]²: ``(xs, ys, Z)``.

    ``xs`` are the x_F (ΔF̄) values, ``ys`` the x_T (ΔTTR) values and
    ``Z[i, j] = evaluate(x_t=ys[i], x_f=xs[j])``: rows follow ΔTTR like the rule table, and the
    layout is the one plotly's ``Surface(x=xs, y=ys, z=Z)`` expects.

    Design section 9.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise ValueError(f"control_surface: n must be an integer >= 2, got {n!r}")
    codes = _rule_codes(rules)
    system = _sampled_system(fuzzy_terms(terms))
    xs = np.linspace(-1.0, 1.0, int(n))
    ys = xs.copy()
    mu_t, mu_f = _input_memberships(ys, system.ttr), _input_memberships(xs, system.force)
    z = _defuzzify(_grid_cuts(mu_t, mu_f, codes), system).reshape(n, n)
    return xs, ys, z


def membership_curves(
    n: int = 201, *, terms: Any = None
) -> dict[str, dict[str, NDArray[np.float64]]]:
    """The terms for plotting: ``{"input": {"x": x, "NB": μ, ...}, "output": {...}}``.

    ``n`` points on each universe ([-1, 1] for the inputs, [-0.5, 0.5] for the output), μ from
    :func:`skfuzzy.gaussmf` of the ``terms`` (as for :func:`evaluate`). ``"input"`` holds the ΔTTR
    terms, ``"force"`` those of ΔF̄ (the same with the design's terms).

    Design section 9.
    """
    t = fuzzy_terms(terms)
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise ValueError(f"membership_curves: n must be an integer >= 2, got {n!r}")
    out: dict[str, dict[str, NDArray[np.float64]]] = {}
    for name, half, centres, sigmas in (
        ("input", 1.0, t.ttr_centres, t.ttr_sigmas),
        ("force", 1.0, t.force_centres, t.force_sigmas),
        ("output", 0.5, t.output_centres, t.output_sigmas),
    ):
        x = np.linspace(-half, half, int(n))
        curves = {"x": x}
        for label, c, sd in zip(LABELS, centres, sigmas, strict=True):
            curves[label] = np.asarray(gaussmf(x, c, sd), dtype=np.float64)
        out[name] = curves
    return out


def normalise_inputs(
    d_ttr: ArrayLike, d_force_rel: ArrayLike, ttr_scale: float = 0.05, force_scale: float = 0.2
) -> tuple[Any, Any]:
    """``(x_T, x_F) = (clip(ΔTTR / ttr_scale, ±1), clip(ΔF̄_rel / force_scale, ±1))``.

    ``d_ttr`` = ΔTTR and ``d_force_rel`` = ΔF̄_rel broadcast; ``ttr_scale``, ``force_scale``
    (``fuzzy.*``, positive) map them on [-1, 1]. Floats for scalar inputs, arrays otherwise.

    Design section 9.
    """
    for key, scale in (("fuzzy.ttr_scale", ttr_scale), ("fuzzy.force_scale", force_scale)):
        if not (math.isfinite(scale) and scale > 0):
            raise ConfigError(f"{key}: {scale!r} is out of range; allowed: (0, 10]")
    x_t = np.clip(np.asarray(d_ttr, dtype=np.float64) / ttr_scale, -1.0, 1.0)
    x_f = np.clip(np.asarray(d_force_rel, dtype=np.float64) / force_scale, -1.0, 1.0)
    return (
        float(x_t) if x_t.ndim == 0 else x_t,
        float(x_f) if x_f.ndim == 0 else x_f,
    )


def evaluate_system(
    system: FuzzySystem, x1: ArrayLike, x2: ArrayLike, *, samples: int = DEFAULT_SAMPLES
) -> Any:
    """MATLAB's ``evalfis([x1 x2], system)``: the output of any two-input, one-output system.

    Inputs broadcast and are clipped to their ranges; a float for scalar inputs, else an array of
    the broadcast shape. The design's shape (:func:`design_form`) is evaluated by
    :func:`evaluate`, bit for bit; any other by the general compiled evaluator
    (:mod:`~rehab_dashboard.core.recovery.general`, Mamdani output sampled at ``samples`` points).

    Design section 9.

    Args:
        system: the fuzzy system.
        x1: values of Input1 (in its unit).
        x2: values of Input2.
        samples: points of a Mamdani output range.
    """
    form = design_form(system)
    if form is not None:
        return evaluate(x1, x2, form[0], terms=form[1])
    _, _, shape = clip_inputs(system, x1, x2)
    z = evaluate_general(system, x1, x2, samples=samples)
    return float(z[0]) if shape == () else z.reshape(shape)


def evaluate_params(p: FuzzyParams, x_t: ArrayLike, x_f: ArrayLike) -> Any:
    """Δε of the system a config's ``fuzzy`` group runs at normalised (x_T, x_F), paper section
    2.1: :func:`evaluate` of ``fuzzy.rules`` and the terms (the design's system, as ever), or
    :func:`evaluate_system` of ``fuzzy.system`` when it is set (its inputs clipped to its ranges).

    Design section 9.

    Args:
        p: the config's ``fuzzy`` group.
        x_t: normalised ΔTTR.
        x_f: normalised ΔF̄.
    """
    if not p.system:
        return evaluate(x_t, x_f, p.rules, terms=p)
    return evaluate_system(system_of(p), x_t, x_f)


def system_surface(
    system: FuzzySystem, n: int = 41, *, samples: int = DEFAULT_SAMPLES
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The control surface of ``system`` on an n×n grid of its input ranges: ``(xs, ys, Z)``,
    ``xs`` along Input2, ``ys`` along Input1, ``Z[i, j]`` the output at (ys[i], xs[j]), the layout
    of :func:`control_surface`.

    Design section 9.

    Args:
        system: the fuzzy system.
        n: points per axis, at least 2.
        samples: points of a Mamdani output range.
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise ValueError(f"system_surface: n must be an integer >= 2, got {n!r}")
    form = design_form(system)
    if form is not None and system.inputs[0].range == system.inputs[1].range == (-1.0, 1.0):
        return control_surface(int(n), form[0], terms=form[1])
    ys = np.linspace(*system.inputs[0].range, int(n))
    xs = np.linspace(*system.inputs[1].range, int(n))
    z = evaluate_general(system, ys[:, None], xs[None, :], samples=samples).reshape(n, n)
    return xs, ys, z
