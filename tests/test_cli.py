"""Every path of ``rehab-dashboard simulate`` and ``fuzzy``, with exit codes and messages."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

import pytest

from rehab_dashboard.cli.main import main
from rehab_dashboard.core.simulation import METRIC_KEYS


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_default_is_a_readable_table_of_both_controllers(capsys):
    code, out, _ = run(capsys, "simulate")
    assert code == 0
    assert "scenario paper-variable-force" in out
    assert "ILIC (recommended law)" in out and "traditional impedance" in out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert len(rows) == 16  # 8 iterations × 2 controllers
    assert "N·m" in out and "rad" in out


def test_constant_target_table_shows_settling(capsys):
    code, out, _ = run(capsys, "simulate", "--scenario", "paper-constant-force")
    assert code == 0 and "settle" in out and "never" in out


def test_json_matches_the_schema(capsys):
    code, out, _ = run(capsys, "simulate", "--scenario", "paper-variable-force", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["scenario"] == "paper-variable-force" and d["seed"] == 0
    assert d["config"]["controller.kp"] == 10.0
    for ctl in ("ilic", "impedance"):
        run_ = d["runs"][ctl]
        assert run_["diverged"] is False
        its = run_["iterations"]
        assert [it["k"] for it in its] == list(range(1, 9))
        for it in its:
            assert list(it)[: len(METRIC_KEYS)] == list(METRIC_KEYS)
            assert it["settling_time"] is None and it["overshoot_pct"] is None
    f = [it["force_rms"] for it in d["runs"]["ilic"]["iterations"]]
    assert f[-1] <= 0.2 * f[0]


def test_json_constant_target_has_settling_numbers(capsys):
    _, out, _ = run(capsys, "simulate", "--scenario", "paper-constant-force", "--json")
    last = json.loads(out)["runs"]["ilic"]["iterations"][-1]
    assert isinstance(last["settling_time"], float) and isinstance(last["overshoot_pct"], float)


def test_one_controller_and_overrides(capsys):
    code, out, _ = run(
        capsys, "simulate", "--controller", "ilic", "--set", "session.iterations=3",
        "--set", "controller.kp=12", "--json",
    )  # fmt: skip
    d = json.loads(out)
    assert code == 0 and list(d["runs"]) == ["ilic"]
    assert len(d["runs"]["ilic"]["iterations"]) == 3 and d["config"]["controller.kp"] == 12.0


def test_config_file(capsys, tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('[exercise]\ntarget = "constant"\namplitude = 2.0\n', encoding="utf-8")
    code, out, _ = run(capsys, "simulate", "--config", str(path), "--json")
    assert code == 0 and json.loads(out)["config"]["exercise.target"] == "constant"


def test_csv_writes_metrics_and_traces_with_units(capsys, tmp_path):
    code, out, _ = run(capsys, "simulate", "--set", "session.iterations=2", "--csv", str(tmp_path))
    assert code == 0 and "CSV written" in out
    with (tmp_path / "metrics_ilic.csv").open(encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["k [1]", "force_rms [N·m]", "force_max [N·m]"] and len(rows) == 3
    with (tmp_path / "traces_impedance.csv").open(encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:4] == ["k [1]", "t [s]", "q1 [rad]", "q2 [rad]"]
    assert len(rows) == 1 + 2 * 1000
    assert float(rows[1001][1]) == 0.0 and rows[1001][0] == "2"


def test_show_config_lists_every_key_with_unit_and_range(capsys):
    code, out, _ = run(capsys, "simulate", "--show-config", "--set", "controller.kp=13")
    assert code == 0
    line = next(line for line in out.splitlines() if line.startswith("controller.kp "))
    assert "13.0" in line and "1/s²" in line and "[0, 10000]" in line
    assert "fuzzy.rules" in out and "limb.recovery_end" in out


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--set", "controller.kp=-1"], ["controller.kp", "-1", "[0, 10000]"]),
        (["--set", "no.such_key=1"], ["no.such_key", "unknown key"]),
        (["--set", "controller.kp=nan"], ["controller.kp", "nan"]),
        (["--set", "session.iterations=abc"], ["session.iterations", "abc"]),
        (["--set", "controller.kp"], ["KEY=VALUE"]),
        (["--set", "fuzzy.rules=NB NB"], ["fuzzy.rules", "25"]),
        (["--set", "fuzzy.rules=" + " ".join(["ZE"] * 24 + ["QQ"])], ["fuzzy.rules", "QQ"]),
        (["--scenario", "no-such-scenario"], ["no-such-scenario", "paper-variable-force"]),
        (["--config", "/no/such/file.toml"], ["cannot read"]),
    ],
)
def test_bad_input_exits_2_with_one_clear_line(capsys, args, words):
    code, out, err = run(capsys, "simulate", *args)
    assert code == 2 and out == ""
    assert err.startswith("rehab-dashboard: error: ") and err.count("\n") == 1
    for w in words:
        assert w in err, (w, err)


@pytest.mark.parametrize(
    ("body", "words"),
    [
        ('[fuzzy]\nrules = [["NB","NB","NB","NB","NB"]]\n', ["fuzzy.rules", "5×5"]),
        ("[controller]\nkp = nan\n", ["controller.kp", "nan"]),
        ('[session]\niterations = "many"\n', ["session.iterations", "'many'"]),
        ("[limb]\nstiffness = -3\n", ["limb.stiffness", "-3", "[0, 10000]"]),
        ("[nonsense]\nx = 1\n", ["nonsense", "unknown section"]),
        ("kp = = 3", ["not valid TOML"]),
    ],
)
def test_bad_config_files_exit_2(capsys, tmp_path, body, words):
    path = tmp_path / "bad.toml"
    path.write_text(body, encoding="utf-8")
    code, out, err = run(capsys, "simulate", "--config", str(path))
    assert code == 2 and out == "" and "Traceback" not in err
    for w in words:
        assert w in err, (w, err)


def test_argparse_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["simulate", "--controller", "pid"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_diverging_session_still_exits_0_and_reports(capsys):
    code, out, _ = run(
        capsys, "simulate", "--controller", "ilic", "--set", "controller.law=printed",
        "--set", "controller.kp=5000", "--set", "controller.rho=5000", "--json",
    )  # fmt: skip
    d = json.loads(out)
    assert code == 0 and d["runs"]["ilic"]["diverged"] is True
    assert d["runs"]["ilic"]["diverged_at"] == 1
    code, out, _ = run(
        capsys, "simulate", "--set", "controller.law=printed", "--set", "controller.kp=5000",
        "--set", "controller.rho=5000",
    )  # fmt: skip
    assert "diverged at iteration 1" in out


def test_fuzzy_surface_and_point(capsys):
    code, out, _ = run(capsys, "fuzzy", "--surface", "5", "--json")
    d = json.loads(out)
    assert code == 0 and len(d["delta_epsilon"]) == 5 and len(d["delta_epsilon"][0]) == 5
    assert abs(d["delta_epsilon"][2][2]) < 1e-9  # zero change in both inputs: hold
    code, out, _ = run(capsys, "fuzzy", "--surface", "3")
    assert code == 0 and "x_T" in out
    code, out, _ = run(capsys, "fuzzy", "--point", "0.5", "0", "--json")
    assert json.loads(out)["delta_epsilon"] > 0.1
    rules = " ".join(["NB"] * 25)
    code, out, _ = run(capsys, "fuzzy", "--point", "0.5", "0", "--set", f"fuzzy.rules={rules}")
    assert code == 0 and float(out.split("=")[-1]) < -0.3  # every rule says NB: cut


@pytest.mark.parametrize(
    "args", [["--surface", "1"], ["--point", "2", "0"], ["--set", "fuzzy.rules=XX"]]
)
def test_fuzzy_bad_input(capsys, args):
    code, _, err = run(capsys, "fuzzy", *args)
    assert code == 2 and "rehab-dashboard: error:" in err


def test_console_script_and_module_run_without_traceback():
    for cmd in (
        [sys.executable, "-m", "rehab_dashboard", "simulate", "--set", "controller.kp=-1"],
        [sys.executable, "-m", "rehab_dashboard", "simulate", "--set", "session.iterations=1"],
    ):
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert "Traceback" not in p.stderr + p.stdout
    assert p.returncode == 0 and "ILIC" in p.stdout


def test_simulate_does_not_load_the_ui_libraries():
    code = (
        "import sys; from rehab_dashboard.cli.main import main; main(['simulate', '--set', "
        "'session.iterations=1', '--json']);"
        "bad = [m for m in ('viser', 'plotly', 'skfuzzy') if m in sys.modules];"
        "sys.stderr.write(repr(bad))"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stderr.strip() == "[]", p.stderr


def test_a_session_file_of_a_future_schema_is_refused(capsys, tmp_path):
    path = tmp_path / "future.json"
    path.write_text(
        json.dumps(
            {
                "format": "rehab-dashboard-session",
                "schema_version": 99,
                "software_version": "9.0",
                "config": {},
            }
        ),
        encoding="utf-8",
    )
    code, out, err = run(capsys, "simulate", "--config", str(path))
    assert code == 2 and out == "" and "schema" in err


def test_show_config_as_json(capsys):
    code, out, _ = run(capsys, "simulate", "--show-config", "--json")
    rows = {r["key"]: r for r in json.loads(out)}
    assert code == 0 and rows["controller.kp"]["unit"] == "1/s²"
    assert (
        rows["controller.kp"]["allowed"] == "[0, 10000]" and len(rows["fuzzy.rules"]["value"]) == 25
    )


def test_fuzzy_prints_no_negative_zero(capsys):
    _, out, _ = run(capsys, "fuzzy", "--point", "0", "0")
    assert out.strip() == "Δε(0, 0) = +0.000000"
    _, out, _ = run(capsys, "fuzzy", "--surface", "5")
    assert "-0.000" not in out


def test_fuzzy_point_and_surface_are_exclusive(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["fuzzy", "--surface", "3", "--point", "0", "0"])
    assert exc.value.code == 2 and "not allowed with" in capsys.readouterr().err


def test_a_spasm_beyond_the_session_is_noted(capsys):
    code, _, err = run(
        capsys, "simulate", "--scenario", "recovering-patient", "--set", "session.iterations=3",
        "--controller", "ilic",
    )  # fmt: skip
    assert code == 0 and "note: limb.spasm_iteration = 8 is beyond" in err


def test_json_and_table_carry_peak_and_rms_torque_of_both_controllers(capsys):
    assert main(["simulate", "--scenario", "paper-variable-force", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    for name in ("ilic", "impedance"):
        its = doc["runs"][name]["iterations"]
        assert all(
            it["peak_torque"] > 0 and 0 < it["torque_rms"] <= it["peak_torque"] for it in its
        )
    peak = [it["peak_torque"] for it in doc["runs"]["ilic"]["iterations"]]
    assert peak[-1] <= 1.1 * peak[0], peak  # the bumpless start: no winding up at t = 0
    assert doc["config"]["sensing.filter_start"] == "slope"
    assert doc["config"]["robot.torque_max"] is None
    assert main(["simulate", "--scenario", "paper-variable-force"]) == 0
    out = capsys.readouterr().out
    assert "peak τ" in out and "RMS τ" in out and "saturated" not in out
    args = ["simulate", "--scenario", "paper-constant-force", "--set", "robot.torque_max=60"]
    assert main([*args, "--set", "session.iterations=2"]) == 0
    out = capsys.readouterr().out
    assert "saturated" in out and "actuator limit 60 N·m" in out


def test_bad_torque_max_and_filter_start_are_refused(capsys):
    assert main(["simulate", "--set", "robot.torque_max=-5"]) == 2
    err = capsys.readouterr().err
    assert "robot.torque_max" in err and "-5" in err and "[1e-06, 1000000]" in err
    assert main(["simulate", "--set", "sensing.filter_start=zero"]) == 2
    err = capsys.readouterr().err
    assert "sensing.filter_start" in err and "slope | measured" in err


def test_a_count_of_one_is_said_in_the_singular(capsys):
    from rehab_dashboard.core.words import agree, numbered

    code, out, _ = run(capsys, "simulate", "--set", "session.iterations=1")
    assert code == 0 and ", 1 iteration, target" in out
    assert (numbered(1, "input"), numbered(2, "input"), numbered(0, "patient")) == (
        "1 input",
        "2 inputs",
        "0 patients",
    )
    assert (agree(1, "does", "do"), agree(3, "does", "do")) == ("does", "do")


@pytest.mark.parametrize(
    "args",
    [["simulate", "--show-config"], ["simulate", "--json"], ["fuzzy", "--point", "0.5", "0"]],
)
def test_a_reader_that_closes_the_pipe_early_gets_no_complaint(args):
    """``rehab-dashboard ... | head``: the reader is gone before the command writes, so its
    writes meet a closed pipe, while the command runs (a long output) or at its end (a short
    one, still in the buffer); the command ends quietly (exit 0, nothing on stderr). Its output
    is block-buffered, as in a user's shell (no PYTHONUNBUFFERED)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    read, write = os.pipe()
    os.close(read)  # before the command has written a byte
    try:
        p = subprocess.run([sys.executable, "-m", "rehab_dashboard", *args], stdout=write,
                           stderr=subprocess.PIPE, text=True, timeout=120, env=env)  # fmt: skip
    finally:
        os.close(write)
    assert p.returncode == 0
    assert p.stderr == ""
