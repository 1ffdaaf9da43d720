"""Any two-input, one-output Mamdani or Sugeno system: real MATLAB files, the default kept to the
bit, the sampling error stated, and random systems through export, import and both evaluators.

Independent evaluations: scikit-fuzzy's control API for the Mamdani files whose methods it can
express (implication min, aggregation max), ``tests/fis_reference.py`` (a plain loop written from
MATLAB's documentation) for the others and for every Sugeno file.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import fis_reference as ref
import numpy as np
import pytest
import skfuzzy as fuzz
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from skfuzzy import control as ctrl

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.config import Config
from rehab_dashboard.core.config.fuzzy_system import (
    DEFUZZ_MAMDANI,
    FuzzySystem,
    Rule,
    Term,
    Variable,
)
from rehab_dashboard.core.recovery import (
    control_surface,
    evaluate,
    evaluate_params,
    evaluate_system,
    system_of,
)
from rehab_dashboard.core.recovery.general import DEFAULT_SAMPLES, evaluate_general
from rehab_dashboard.library.fis import FisError, fis_system, fis_text, fis_values

DATA = Path(__file__).parent / "data"
FILES = sorted((DATA / "fis").glob("*.fis"))
REFUSED = {"fuzzy_pid_mamdani_2in_3out.fis", "rl_anfis_sugeno_3in_1out.fis"}
READ = [f for f in FILES if f.name not in REFUSED]

SKFUZZY_TOL = 1e-4
"""|ours − skfuzzy| / output width allowed for centroid and bisector. skfuzzy samples each
variable (here 4001 points, the input point added to each input universe so its membership is
exact) and integrates the piecewise-linear aggregate with the cut crossings inserted; ours
samples the output at 1001 points. Measured: at most 4.2e-6 over the files."""
SAMPLING_TOL = 1e-5
"""|ours − fine-grid reference| / output width for centroid and bisector at the default 1001
samples (reference: 200001 points). Measured over the Mamdani files: centroid 2.8e-6, bisector
1.3e-6; mom, som and lom 0.9e-3 (less than one sample step, 1e-3)."""


def _system(path: Path) -> FuzzySystem:
    return fis_system(path.read_bytes(), source=path.name)


def _points(s: FuzzySystem, n: int, seed: int) -> list[tuple[float, float]]:
    """Points of the input ranges (a few outside, to be clipped) where some rule fires."""
    rng = np.random.default_rng(seed)
    (a, b), (c, d) = s.inputs[0].range, s.inputs[1].range
    out: list[tuple[float, float]] = []
    while len(out) < n:
        x, y = rng.uniform(a - 0.1 * (b - a), b + 0.1 * (b - a)), rng.uniform(c, d)
        strengths = ref.strengths(s, min(max(x, a), b), y)
        fired = [f for r, f in zip(s.rules, strengths, strict=True) if r.consequent]
        if max(fired, default=0.0) > 0.05:
            out.append((float(x), float(y)))
    return out


# -- the default system, bit for bit --------------------------------------------------------
def test_the_default_system_gives_the_values_it_gave_before() -> None:
    """tests/data/fis_default_values.json holds Δε computed by the evaluator before the general
    one existed; every path that runs the default system gives those values exactly."""
    saved = json.loads((DATA / "fis_default_values.json").read_text(encoding="utf-8"))
    xs, _ys, z = control_surface(41)
    assert xs.tolist() == saved["grid"]
    assert z.tolist() == saved["surface"]
    pts = np.array(saved["points"])
    default = system_of(Config().fuzzy)
    assert [evaluate(a, b) for a, b in pts] == saved["default"]
    assert [evaluate_system(default, a, b) for a, b in pts] == saved["default"]
    assert [evaluate_params(Config().fuzzy, a, b) for a, b in pts] == saved["default"]
    other = Config().with_overrides({"fuzzy.rules": " ".join(saved["other_rules"])}).fuzzy
    assert [evaluate_system(system_of(other), a, b) for a, b in pts] == saved["other"]
    # the exported default read back is the same system, on the same path
    back = Config().with_overrides(fis_values(fis_text(Config().fuzzy))).fuzzy
    assert back == Config().fuzzy and back.system == ""


# -- real MATLAB files -----------------------------------------------------------------------
def _skfuzzy(s: FuzzySystem, x1: float, x2: float) -> float:
    """skfuzzy's control API built from ``s`` (its own membership functions)."""
    fns = {
        "trimf": lambda u, p: fuzz.trimf(u, p[:3]),
        "trapmf": lambda u, p: fuzz.trapmf(u, p[:4]),
        "gaussmf": lambda u, p: fuzz.gaussmf(u, p[1], p[0]),
        "gbellmf": lambda u, p: fuzz.gbellmf(u, p[0], p[1], p[2]),
        "sigmf": lambda u, p: fuzz.sigmf(u, p[1], p[0]),
    }
    variables = []
    for i, (v, x) in enumerate(zip((*s.inputs, s.output), (x1, x2, None), strict=True)):
        u = np.linspace(*v.range, 4001)
        u = np.union1d(u, [x]) if x is not None else u
        var = ctrl.Antecedent(u, f"in{i}") if x is not None else ctrl.Consequent(u, "out")
        if x is None:
            var.defuzzify_method = s.defuzz_method
        for j, t in enumerate(v.terms):
            var[f"t{j}"] = fns[t.kind](u, t.params)
        variables.append(var)
    a, b, out = variables
    and_f = np.fmin if s.and_method == "min" else np.multiply
    or_f = np.fmax if s.or_method == "max" else (lambda p, q: p + q - p * q)
    rules = []
    for r in s.rules:
        if r.consequent == 0:
            continue
        parts = [
            ~var[f"t{abs(k) - 1}"] if k < 0 else var[f"t{k - 1}"]
            for var, k in zip((a, b), r.antecedent, strict=True)
            if k != 0
        ]
        ante = (
            parts[0]
            if len(parts) == 1
            else (parts[0] & parts[1] if r.connection == 1 else parts[0] | parts[1])
        )
        rules.append(
            ctrl.Rule(ante, out[f"t{r.consequent - 1}"] % r.weight, and_func=and_f, or_func=or_f)
        )
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), clip_to_bounds=True)
    sim.input["in0"] = min(max(x1, s.inputs[0].range[0]), s.inputs[0].range[1])
    sim.input["in1"] = min(max(x2, s.inputs[1].range[0]), s.inputs[1].range[1])
    sim.compute()
    return float(sim.output["out"])


def _cli_point(capsys: pytest.CaptureFixture[str], path: Path, x: float, y: float) -> float:
    code = main(["fuzzy", "--fis", str(path), "--point", repr(x), repr(y), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return float(json.loads(captured.out)["output"])


def test_the_files_cover_what_the_evaluator_reads() -> None:
    systems = [_system(f) for f in READ]
    assert {s.type for s in systems} == {"mamdani", "sugeno"}
    assert {s.imp_method for s in systems} == {"min", "prod"}
    assert {s.agg_method for s in systems} >= {"max", "sum"}
    kinds = {t.kind for s in systems for v in (*s.inputs, s.output) for t in v.terms}
    assert kinds >= {"trimf", "trapmf", "gaussmf", "gbellmf", "constant", "linear"}
    rules = [r for s in systems for r in s.rules]
    assert any(min(r.antecedent) < 0 for r in rules) and any(0 in r.antecedent for r in rules)
    assert {len(v.terms) for s in systems for v in s.inputs} >= {3, 4, 5, 7}


@pytest.mark.parametrize("path", READ, ids=lambda p: p.stem)
def test_cli_point_agrees_with_an_independent_evaluation(
    capsys: pytest.CaptureFixture[str], path: Path
) -> None:
    s = _system(path)
    width = s.output.range[1] - s.output.range[0]
    skfuzzy_can = s.type == "mamdani" and s.imp_method == "min" and s.agg_method == "max"
    for x, y in _points(s, 4, seed=len(path.name)):
        ours = _cli_point(capsys, path, x, y)
        if s.type == "sugeno":
            assert ours == pytest.approx(ref.evaluate(s, x, y), rel=1e-12, abs=1e-12 * width)
        elif skfuzzy_can:
            assert abs(ours - _skfuzzy(s, x, y)) <= SKFUZZY_TOL * width, (x, y)
        else:  # prod implication or sum aggregation: skfuzzy's control API has neither
            assert abs(ours - ref.evaluate(s, x, y, grid=20001)) <= SKFUZZY_TOL * width, (x, y)


@pytest.mark.parametrize("path", READ, ids=lambda p: p.stem)
def test_export_import_export_is_byte_identical(path: Path) -> None:
    s = _system(path)
    text = fis_text(s)
    assert fis_system(text) == s
    assert fis_text(fis_system(text)) == text
    cfg = Config().with_overrides(fis_values(path.read_bytes()))
    assert fis_text(cfg.fuzzy) == text


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_other_numbers_of_inputs_or_outputs_are_refused_in_one_line(
    capsys: pytest.CaptureFixture[str], name: str
) -> None:
    code = main(["fuzzy", "--fis", str(DATA / "fis" / name), "--point", "0", "0"])
    err = capsys.readouterr().err.strip().splitlines()
    want = {"fuzzy_pid": "2 inputs and 3 outputs", "rl_anfis_": "3 inputs and 1 output"}[name[:9]]
    assert code == 2 and len(err) == 1
    assert err[0].endswith(f"{name}: {want}; allowed: 2 inputs (ΔTTR, ΔF̄) and 1 output (Δε)")


def test_an_input_outside_its_range_is_clipped_with_one_line(
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = DATA / "fis" / "water_tank_mamdani_prod_probor_sum_3x5.fis"
    inside = _cli_point(capsys, path, 1.0, 20.0)
    code = main(["fuzzy", "--fis", str(path), "--point", "1", "50", "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and float(json.loads(out)["output"]) == inside
    lines = err.strip().splitlines()
    assert lines[-1] == (
        "rehab-dashboard: note: Water level prev = 50 is outside its range [5 20]: clipped to "
        "20, as evalfis does"
    )


# -- the sampling error of the Mamdani output ------------------------------------------------
@pytest.mark.parametrize("method", DEFUZZ_MAMDANI)
def test_sampling_error_against_a_fine_grid(method: str) -> None:
    step = 1.0 / (DEFAULT_SAMPLES - 1)  # one sample step, as a share of the width
    tol = SAMPLING_TOL if method in ("centroid", "bisector") else step * (1 + 1e-9)
    for name in ("balancing_robot_mamdani_5x5", "water_tank_mamdani_prod_probor_sum_3x5",
                 "lab6_mamdani_gauss_output_3x3"):  # fmt: skip
        s = dataclasses.replace(_system(DATA / "fis" / f"{name}.fis"), defuzz_method=method)
        width = s.output.range[1] - s.output.range[0]
        pts = _points(s, 3, seed=7)
        ours = evaluate_general(s, [p[0] for p in pts], [p[1] for p in pts])
        for (x, y), z in zip(pts, ours, strict=True):
            fine = ref.evaluate(s, x, y, grid=200001)
            assert abs(z - fine) <= tol * width, (name, method, x, y, z, fine)


# -- random systems: export, import, compiled against plain ---------------------------------
_MF = {
    "trimf": 3, "trapmf": 4, "gaussmf": 2, "gauss2mf": 4, "gbellmf": 3, "sigmf": 2,
    "dsigmf": 4, "psigmf": 4, "pimf": 4, "smf": 2, "zmf": 2,
}  # fmt: skip


@st.composite
def _term(draw: st.DrawFn, lo: float, hi: float, i: int) -> Term:
    kind = draw(st.sampled_from(sorted(_MF)))
    w = hi - lo
    at = st.floats(lo - 0.2 * w, hi + 0.2 * w, allow_nan=False)
    width = st.floats(0.02 * w, w, allow_nan=False)
    slope = st.floats(-40 / w, 40 / w, allow_nan=False)
    if kind in ("trimf", "trapmf", "pimf"):
        p = tuple(sorted(draw(at) for _ in range(_MF[kind])))
    elif kind == "gaussmf":
        p = (draw(width), draw(at))
    elif kind == "gauss2mf":
        p = (draw(width), draw(at), draw(width), draw(at))
    elif kind == "gbellmf":
        p = (draw(width), draw(st.floats(0.5, 4)), draw(at))
    elif kind in ("sigmf", "smf", "zmf"):
        p = (draw(slope), draw(at)) if kind == "sigmf" else tuple(sorted((draw(at), draw(at))))
    else:
        p = (draw(slope), draw(at), draw(slope), draw(at))
    return Term(f"t{i}", kind, p)


@st.composite
def _variable(draw: st.DrawFn, name: str, sugeno_output: bool = False) -> Variable:
    lo = draw(st.floats(-100, 100, allow_nan=False))
    hi = lo + draw(st.floats(0.1, 200, allow_nan=False))
    n = draw(st.integers(2, 9))
    if sugeno_output:
        coef = st.floats(-10, 10, allow_nan=False)
        terms = tuple(
            Term(f"o{i}", "constant", (draw(coef),)) if draw(st.booleans())
            else Term(f"o{i}", "linear", (draw(coef), draw(coef), draw(coef)))
            for i in range(n)
        )  # fmt: skip
    else:
        terms = tuple(draw(_term(lo, hi, i)) for i in range(n))
    return Variable(name, (lo, hi), terms)


@st.composite
def _systems(draw: st.DrawFn) -> FuzzySystem:
    sugeno = draw(st.booleans())
    a, b = draw(_variable("in 1")), draw(_variable("in2"))
    out = draw(_variable("out", sugeno_output=sugeno))
    rules = []
    for _ in range(draw(st.integers(1, 30))):
        ante = (
            draw(st.integers(-len(a.terms), len(a.terms))),
            draw(st.integers(-len(b.terms), len(b.terms))),
        )
        if ante == (0, 0):
            ante = (1, 0)
        lo = 0 if sugeno else -len(out.terms)
        weight = draw(st.sampled_from([1.0, 0.5, 0.25, 0.8]))
        rules.append(
            Rule(ante, draw(st.integers(lo, len(out.terms))), weight, draw(st.sampled_from([1, 2])))
        )
    return FuzzySystem.build(
        "random", "sugeno" if sugeno else "mamdani",
        (draw(st.sampled_from(["min", "prod"])), draw(st.sampled_from(["max", "probor"])),
         draw(st.sampled_from(["min", "prod"])), draw(st.sampled_from(["max", "sum", "probor"])),
         draw(st.sampled_from(["wtaver", "wtsum"] if sugeno else list(DEFUZZ_MAMDANI)))),
        (a, b), out, tuple(rules),
    )  # fmt: skip


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    s=_systems(),
    u=st.lists(st.tuples(st.floats(-0.2, 1.2), st.floats(-0.2, 1.2)), min_size=3, max_size=3),
)
def test_random_systems_round_trip_and_agree_with_the_plain_loop(
    s: FuzzySystem, u: list[tuple[float, float]]
) -> None:
    text = fis_text(s)
    back = fis_system(text)
    assert back == s and fis_text(back) == text
    (a, b), (c, d) = s.inputs[0].range, s.inputs[1].range
    pts = [(a + p * (b - a), c + q * (d - c)) for p, q in u]
    ours = evaluate_general(back, [p[0] for p in pts], [p[1] for p in pts])
    width = s.output.range[1] - s.output.range[0]
    for (x, y), z in zip(pts, ours, strict=True):
        plain = ref.evaluate(s, x, y, grid=DEFAULT_SAMPLES)  # the same output samples
        if s.type == "sugeno":
            assert z == pytest.approx(plain, rel=1e-9, abs=1e-9 * max(1.0, abs(plain)))
        elif s.defuzz_method == "centroid":
            assert abs(z - plain) <= 1e-9 * width
        else:  # bisector within a segment; the maxima on the same samples, level 1e-12
            assert abs(z - plain) <= width / (DEFAULT_SAMPLES - 1) * (1 + 1e-9)


def test_a_system_that_is_not_one_is_refused_naming_the_part() -> None:
    s = _system(DATA / "fis" / "compound_pendulum_mamdani_3x3.fis")
    text = fis_text(s).replace("\n1 1, 1 (1) : 1\n", "\n4 1, 1 (1) : 1\n", 1)
    with pytest.raises(FisError, match=r"rule 1: names term 4 of Input1 \(Error\); allowed: ±1"):
        fis_system(text)


def test_a_session_runs_a_file_of_other_ranges_clipping_its_inputs() -> None:
    """In the therapy loop x_T, x_F ∈ [-1, 1] are clipped to the file's input ranges, its output is
    Δε before the limits, and the config says so in one note."""
    from rehab_dashboard.core.simulation import run_session
    from rehab_dashboard.library.scenarios import scenario_config

    path = DATA / "fis" / "simulink_mamdani_3x3_dontcare.fis"  # inputs [-2 2], [-0.05 0.05]
    values = fis_values(path.read_bytes())
    cfg = scenario_config("recovering-patient").with_overrides(
        {**values, "session.iterations": 4, "limb.spasm_iteration": 3}
    )
    s = system_of(cfg.fuzzy)
    assert cfg.notes() == [
        "fuzzy.system 'fis': input ranges [-2 2] and [-0.05 0.05], output [-0.5 0.5]; in a "
        "session the normalised ΔTTR and ΔF̄ (in [-1, 1]) are clipped to the input ranges and "
        "its output is clamped to Δε ∈ [-0.5, 0.5]"
    ]
    run = run_session(cfg, ("ilic",)).ilic
    steps = run.metrics[1:]
    assert any(abs(m.x_f) > 0.05 for m in steps)  # an input the file's range clips
    for m in steps:
        assert m.delta_epsilon == evaluate_system(s, m.x_t, m.x_f)
        clipped = evaluate_system(s, m.x_t, min(max(m.x_f, -0.05), 0.05))
        assert m.delta_epsilon == clipped
