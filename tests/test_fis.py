"""The fuzzy system as MATLAB .fis: export, import, refusals, and skfuzzy built from the file."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from skfuzzy import control as ctrl
from skfuzzy import gaussmf

from rehab_dashboard import Config, run_session
from rehab_dashboard.core.recovery import INPUT_UNIVERSE, OUTPUT_UNIVERSE, evaluate
from rehab_dashboard.library.fis import FisError, fis_text, fis_values
from rehab_dashboard.library.io import load_session, save_session, session_from_result
from rehab_dashboard.library.loaders import expand_file_keys
from rehab_dashboard.library.scenarios import scenario_config

ROOT = Path(__file__).resolve().parents[1]

# A system as MATLAB's Fuzzy Logic Designer saves one: other names, widths, centres and rules.
MATLAB_FIS = """[System]
Name='clinic'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=25
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='movement'
Range=[-1 1]
NumMFs=5
MF1='much_worse':'gaussmf',[0.3 -0.9]
MF2='worse':'gaussmf',[0.18 -0.4]
MF3='same':'gaussmf',[0.25 0.05]
MF4='better':'gaussmf',[0.2 0.45]
MF5='much_better':'gaussmf',[0.35 1]

[Input2]
Name='force'
Range=[-1 1]
NumMFs=5
MF1='drop':'gaussmf',[0.22 -1]
MF2='dip':'gaussmf',[0.15 -0.6]
MF3='flat':'gaussmf',[0.3 0]
MF4='rise':'gaussmf',[0.2 0.55]
MF5='jump':'gaussmf',[0.25 0.95]

[Output1]
Name='change'
Range=[-0.5 0.5]
NumMFs=5
MF1='cut':'gaussmf',[0.1 -0.45]
MF2='ease':'gaussmf',[0.06 -0.2]
MF3='hold':'gaussmf',[0.08 0]
MF4='raise':'gaussmf',[0.05 0.3]
MF5='push':'gaussmf',[0.12 0.5]

[Rules]
"""
_RULES = "NB NB NS NB NB NS NS ZE NS NB ZE ZE ZE NS NS PS PS PS ZE NS PB PB PS PS ZE".split()
MATLAB_FIS += "".join(
    f"{c // 5 + 1} {c % 5 + 1}, {'NB NS ZE PS PB'.split().index(lab) + 1} (1) : 1\n"
    for c, lab in enumerate(_RULES)
)


def _skfuzzy_from_fis(text: str) -> ctrl.ControlSystem:
    """skfuzzy's control system built from the text of a .fis, independently of fis.py."""
    sections = re.split(r"^\[(\w+)\]\s*$", text, flags=re.M)[1:]
    body = dict(zip(sections[::2], sections[1::2], strict=True))
    variables = []
    for name, universe, kind in (
        ("Input1", INPUT_UNIVERSE, ctrl.Antecedent),
        ("Input2", INPUT_UNIVERSE, ctrl.Antecedent),
        ("Output1", OUTPUT_UNIVERSE, ctrl.Consequent),
    ):
        var = kind(universe, name)
        for i, (sigma, c) in enumerate(re.findall(r"'gaussmf',\[(\S+) (\S+)\]", body[name]), 1):
            var[str(i)] = gaussmf(universe, float(c), float(sigma))
        variables.append(var)
    a, b, out = variables
    rules = [
        ctrl.Rule(a[i] & b[j], out[k])
        for i, j, k in re.findall(r"^(\d) (\d), (\d) \(1\) : 1$", body["Rules"], flags=re.M)
    ]
    assert len(rules) == 25
    return ctrl.ControlSystem(rules)


def test_export_import_export_is_byte_identical(tmp_path: Path) -> None:
    cfg = Config().with_overrides(fis_values(MATLAB_FIS))
    first = fis_text(cfg.fuzzy)
    again = Config().with_overrides(fis_values(first.encode("ascii")))
    assert fis_text(again.fuzzy).encode() == first.encode()
    assert again.fuzzy.rules == tuple(_RULES)
    default = fis_text(Config().fuzzy)
    assert fis_text(Config().with_overrides(fis_values(default)).fuzzy) == default
    assert Config().with_overrides(fis_values(default)).fuzzy == Config().fuzzy


def test_export_is_the_mamdani_system_of_the_design() -> None:
    text = fis_text(Config().fuzzy)
    wanted = """Type='mamdani' NumInputs=2 NumOutputs=1 AndMethod='min' OrMethod='max'
    ImpMethod='min' AggMethod='max' DefuzzMethod='centroid' [Input1] [Input2] [Output1]
    NumRules=25""".split()
    for line in wanted:
        assert line in text.splitlines()
    assert text.count("'gaussmf'") == 15
    assert "1 1, 1 (1) : 1" in text and "3 3, 3 (1) : 1" in text


def test_imported_system_agrees_with_skfuzzy_built_from_the_file() -> None:
    cfg = Config().with_overrides(fis_values(MATLAB_FIS))
    reference = _skfuzzy_from_fis(MATLAB_FIS)
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1, 1, (50, 2))
    ours = evaluate(pts[:, 0], pts[:, 1], cfg.fuzzy.rules, terms=cfg.fuzzy)
    worst = 0.0
    for (xt, xf), z in zip(pts, ours, strict=True):
        sim = ctrl.ControlSystemSimulation(reference, cache=False)
        sim.input["Input1"] = float(xt)
        sim.input["Input2"] = float(xf)
        sim.compute()
        worst = max(worst, abs(float(z) - float(sim.output["Output1"])))
    assert worst < 1e-12, worst  # measured: about 1e-14
    default = evaluate(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(ours - default)) > 0.05  # the file's terms are really used


def _refused(text: str) -> str:
    with pytest.raises(FisError) as err:
        fis_values(text, source="x.fis")
    msg = str(err.value)
    assert msg.startswith("fuzzy.fis: x.fis: ") and "\n" not in msg
    return msg


def test_refusals_name_the_reason() -> None:
    good = fis_text(Config().fuzzy)
    assert "3 inputs" in _refused(
        good.replace("NumInputs=2", "NumInputs=3")
        + "\n[Input3]\nName='x'\nRange=[-1 1]\nNumMFs=0\n"
    )
    one = good.replace("NumInputs=2", "NumInputs=1").split("[Input2]")[0]
    one += "[Output1]" + good.split("[Output1]")[1]
    assert "1 input and 1 output; allowed" in _refused(one)  # a count in its number
    sugeno = good.replace("Type='mamdani'", "Type='sugeno'")
    assert "DefuzzMethod of a Sugeno system: 'centroid'; allowed: wtaver | wtsum" in _refused(
        sugeno
    )
    assert "Input1 term 2: trimf [0 -0.5 1]; allowed: a ≤ b ≤ c" in _refused(
        good.replace(
            "MF2='NS':'gaussmf',[0.21233045007200477 -0.5]", "MF2='NS':'trimf',[0 -0.5 1]", 1
        )
    )
    assert "Input1 term 2: 'cosmf'; allowed: trimf | trapmf" in _refused(
        good.replace("MF2='NS':'gaussmf'", "MF2='NS':'cosmf'", 1)
    )
    three = re.sub(r"MF[45]=.*\n", "", good, count=2)
    assert "NumMFs=5 but 3 terms" in _refused(three)
    assert "term 6 of Output1" in _refused(good.replace("5 5, 4 (1) : 1", "5 5, 6 (1) : 1"))
    assert "term 7 of Input1" in _refused(good.replace("5 5, 4 (1) : 1", "7 5, 4 (1) : 1"))
    assert "no input term (0 0)" in _refused(good.replace("5 5, 4 (1) : 1", "0 0, 4 (1) : 1"))
    assert "24 rules (NumRules=25)" in _refused(good.replace("5 5, 4 (1) : 1\n", ""))
    assert "weight 1.5; allowed: [0, 1]" in _refused(good.replace("5 5, 4 (1)", "5 5, 4 (1.5)"))
    assert "connection 3" in _refused(good.replace("5 5, 4 (1) : 1", "5 5, 4 (1) : 3"))
    assert "AndMethod: 'mean'; allowed: min | prod" in _refused(
        good.replace("AndMethod='min'", "AndMethod='mean'")
    )
    assert "Input1: range [10 0]; allowed: lo < hi" in _refused(
        good.replace("Range=[-1 1]", "Range=[10 0]", 1)
    )
    # narrower than the editor's fields can follow (a sigmoid's slope would pass the bound)
    assert "Input1: range [0 1e-300]; allowed: lo < hi, at least 1e-09 apart" in _refused(
        good.replace("Range=[-1 1]", "Range=[0 1e-300]", 1)
    )
    assert "not a .fis" in _refused("hello")


def test_other_shapes_become_fuzzy_system() -> None:
    """OR, prod, other ranges and other term counts are read (as fuzzy.system), not refused."""
    good = fis_text(Config().fuzzy)
    for edit in (
        good.replace("5 5, 4 (1) : 1", "5 5, 4 (1) : 2"),
        good.replace("AndMethod='min'", "AndMethod='prod'"),
        good.replace("Range=[-1 1]", "Range=[-2 2]", 1),
        good.replace("5 5, 4 (1) : 1", "5 5, 4 (0.5) : 1"),
    ):
        values = fis_values(edit)
        assert set(values) == {"fuzzy.system"}
        cfg = Config().with_overrides(values)
        assert fis_text(cfg.fuzzy) == edit


def test_the_config_keeps_the_terms_in_session_files(tmp_path: Path) -> None:
    path = tmp_path / "clinic.fis"
    path.write_text(MATLAB_FIS, encoding="ascii")
    cfg = scenario_config("recovering-patient").with_overrides(
        expand_file_keys({"fuzzy.fis": str(path), "session.iterations": 3})
    )
    assert cfg.fuzzy.fis == str(path.resolve())
    assert cfg.fuzzy.ttr_sigmas == (0.3, 0.18, 0.25, 0.2, 0.35)
    result = run_session(cfg, ("ilic",))
    saved = save_session(session_from_result(result, "fis"), tmp_path / "s.json")
    path.unlink()  # the session file holds the values, not a reference to the file
    back = load_session(saved).config
    assert back.fuzzy == cfg.fuzzy


def test_cli_exports_and_reads_fis(tmp_path: Path) -> None:
    out = tmp_path / "rules.fis"
    run = [sys.executable, "-m", "rehab_dashboard", "fuzzy"]
    subprocess.run([*run, "--export-fis", str(out)], check=True, cwd=ROOT, capture_output=True)
    assert out.read_text(encoding="ascii") == fis_text(Config().fuzzy)
    src = tmp_path / "clinic.fis"
    src.write_text(MATLAB_FIS, encoding="ascii")
    res = subprocess.run(
        [*run, "--fis", str(src), "--point", "0.3", "-0.2", "--json"],
        check=True, cwd=ROOT, capture_output=True, text=True,
    )  # fmt: skip
    value = json.loads(res.stdout)["delta_epsilon"]
    cfg = Config().with_overrides(fis_values(MATLAB_FIS))
    assert value == pytest.approx(evaluate(0.3, -0.2, cfg.fuzzy.rules, terms=cfg.fuzzy), abs=1e-12)
    bad = ROOT / "tests" / "data" / "fis" / "rl_anfis_sugeno_3in_1out.fis"
    res = subprocess.run([*run, "--fis", str(bad)], cwd=ROOT, capture_output=True, text=True)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip().splitlines() == [
        f"rehab-dashboard: error: fuzzy.fis: {bad}: 3 inputs and 1 output; allowed: 2 inputs "
        "(ΔTTR, ΔF̄) and 1 output (Δε)"
    ]
