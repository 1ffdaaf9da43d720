"""The patient twin: the limb model fitted to recordings made from known patients, bad recordings
refused, the twin as a session file that simulate and cohort read, and what the report says."""

from __future__ import annotations

import html
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import rehab_dashboard as rd
from rehab_dashboard.cli.main import main
from rehab_dashboard.core.config import Config
from rehab_dashboard.core.limb import limb_model, limb_state, spasm_weights
from rehab_dashboard.core.limb_batch import limb_torques
from rehab_dashboard.core.reference import desired_trajectory, target_profile
from rehab_dashboard.library.importer import read_recording, write_recording_csv
from rehab_dashboard.library.io import load_session
from rehab_dashboard.library.recorded_target import recorded_target
from rehab_dashboard.library.recording import Recording
from rehab_dashboard.library.twin import DEFAULT_FIT, fit_twin, parse_fit_keys
from rehab_dashboard.library.twin_checks import TwinError
from rehab_dashboard.library.twin_model import columns, model_torque, prepare
from rehab_dashboard.library.twin_synth import synthetic_case, synthetic_recording

SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "clinic-sample.csv"


def run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def refused(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    code, out, err = run(capsys, *args)
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# -- the model is the core's ----------------------------------------------------------------------
def test_the_batch_limb_torque_is_the_kernels_on_every_sample() -> None:
    cfg = rd.make_config("recovering-patient").with_overrides(
        {"session.iterations": 3, "limb.spasm_iteration": 2, "limb.rest1": 0.2}
    )
    run_ = rd.run_session(cfg, ["ilic"]).ilic
    for it in run_.iterations:
        tr = it.trace
        qd, qd_dot, _ = desired_trajectory(tr.t)
        f0 = cfg.exercise.amplitude * target_profile(tr.t, cfg.exercise.target)[0]
        limb = limb_model(cfg.limb, limb_state(cfg.limb, it.k, 3))
        w = spasm_weights(tr.t, cfg.limb.spasm_start, cfg.limb.spasm_duration)
        got = limb_torques(tr.q, tr.qdot, qd, qd_dot, f0, w, limb)
        np.testing.assert_allclose(got, tr.F, rtol=1e-12, atol=1e-12, err_msg=f"k={it.k}")


def test_a_jacobian_column_is_the_models_exact_derivative() -> None:
    cfg = rd.make_config("paper-constant-force").with_overrides({"session.iterations": 2})
    rec = synthetic_recording(cfg, seed=3)
    reps = prepare(rec, Config(), recorded_target(rec, cfg))
    keys = ("stiffness", "damping", "rom", "effort", "rest1", "rest2")
    x = np.array([31.0, 0.7, 0.8, 0.6, 0.1, -0.2])
    jac = columns(reps[0], keys, x)
    for j in range(len(keys)):
        h = np.zeros(len(keys))
        h[j] = 1e-4
        fd = (model_torque(reps[0], keys, x + h) - model_torque(reps[0], keys, x - h)) / 2e-4
        np.testing.assert_allclose(jac[..., j], fd, rtol=1e-6, atol=1e-7, err_msg=keys[j])


# -- known patients --------------------------------------------------------------------------------
def test_the_twin_gives_back_known_patients_within_their_intervals() -> None:
    """Eight short recordings (4 repetitions): the 95 % intervals hold the truth about as often
    as they should, no estimate is more than 4 standard errors off, and they are narrow."""
    inside = total = 0
    for case in (0, 1, 2, 3, 5, 6, 7, 8):  # recovery below 1: the robot deflects the limb
        _, rec, truth = synthetic_case(case, repetitions=4)
        fit = fit_twin(rec, Config())
        assert fit.keys == DEFAULT_FIT
        assert set(fit.identifiable) == set(DEFAULT_FIT), fit.warnings
        for k in fit.identifiable:
            e = fit.estimate(k)
            inside += e.low <= truth[k] <= e.high
            total += 1
            assert abs(e.value - truth[k]) < 4 * e.se, (case, k, e, truth[k])
            assert e.high - e.value < 0.02 * truth[k]  # within 2 % of the value
        assert min(fit.stats.r2) > 0.999
    assert inside / total >= 0.85, (inside, total)


def test_a_patient_the_robot_never_deflects_is_called_unreliable_and_the_interval_misses() -> None:
    _, rec, truth = synthetic_case(4)  # recovery 1: the limb's path is the desired one
    fit = fit_twin(rec, Config())
    assert "stiffness" not in fit.identifiable
    stiff = fit.estimate("stiffness")
    assert not stiff.low <= truth["stiffness"] <= stiff.high  # the warning is needed
    (words,) = [w for w in fit.warnings if w.startswith("stiffness may be off by about")]
    assert "the encoders' noise" in words and "how far the robot deflected the limb" in words


@pytest.mark.slow
def test_fifty_known_patients_every_identifiable_parameter_covered_in_90_percent() -> None:
    inside = dict.fromkeys(DEFAULT_FIT, 0)
    told = dict.fromkeys(DEFAULT_FIT, 0)
    for i in range(50):
        _, rec, truth = synthetic_case(i)
        fit = fit_twin(rec, Config())
        for k in fit.identifiable:
            e = fit.estimate(k)
            told[k] += 1
            inside[k] += e.low <= truth[k] <= e.high
    for k in DEFAULT_FIT:
        assert told[k] >= 40, (k, told)
        assert inside[k] / told[k] >= 0.9, (k, inside[k], told[k])


def test_the_sample_per_repetition_shows_the_recovery_and_where_the_spasm_was() -> None:
    fit = rd.fit_twin(SAMPLE, per_repetition=True)
    (burst,) = fit.bursts  # the sample's patient has a spasm in repetition 8, 0.3–0.7 s, gain 3
    assert burst.k == 8
    assert burst.start == pytest.approx(0.3, abs=0.03)
    assert burst.start + burst.duration == pytest.approx(0.7, abs=0.03)
    assert burst.gain == pytest.approx(3.0, abs=0.15)
    assert burst.describe().startswith("stiffness burst in repetition 8 from 0.30 s to 0.69 s")
    roms = [r.stats.x[2] for r in fit.repetitions]
    assert roms[0] == pytest.approx(0.4 + 0.6 * 0.3, abs=0.01)  # recovery 0.3 → 0.9
    assert roms[-1] == pytest.approx(0.4 + 0.6 * 0.9, abs=0.01)
    limb = fit.config.limb
    assert (limb.recovery, limb.recovery_end) == pytest.approx((0.3, 0.9), abs=0.01)
    assert limb.stiffness == pytest.approx(30.0, rel=0.01)
    assert limb.damping == pytest.approx(0.5, rel=0.05)
    assert (limb.spasm_iteration, limb.spasm_gain) == (8, burst.gain)
    assert any(
        w.startswith("one set of parameters fits this recording poorly") for w in fit.warnings
    )


# -- the command line, the API, the twin file ------------------------------------------------
def test_fit_writes_a_twin_that_simulate_and_cohort_read(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg, _, truth = synthetic_case(2, repetitions=3)
    log = tmp_path / "patient.csv"
    write_recording_csv(rd.run_session(cfg, ["ilic"]).ilic, log)
    twin = tmp_path / "twin.json"
    code, out, _ = run(capsys, "fit", str(log), "--json", "--out", str(twin))
    assert code == 0
    doc = json.loads(out)
    api = rd.fit_twin(log)
    assert [e["value"] for e in doc["estimates"]] == [e.value for e in api.stats.estimates]
    assert doc["identifiable"] == [f"limb.{k}" for k in DEFAULT_FIT]
    saved = load_session(twin)
    for e in doc["estimates"]:
        assert getattr(saved.config.limb, e["key"].removeprefix("limb.")) == e["value"]
        assert abs(e["value"] - truth[e["key"][5:]]) < 0.01 * truth[e["key"][5:]]
    assert "twin fitted to patient.csv" in saved.note
    code, out, _ = run(capsys, "simulate", "--config", str(twin), "--json")
    assert code == 0 and len(json.loads(out)["runs"]["ilic"]["iterations"]) == 3
    spec = tmp_path / "around.toml"
    spec.write_text(
        'name = "around"\nconfig = "twin.json"\nn = 2\nseed = 1\ncontrollers = ["ilic"]\n'
        '[set]\n"session.iterations" = 2\n'
        '[vary]\n"limb.stiffness" = { dist = "uniform", low = 20, high = 40 }\n',
        encoding="utf-8",
    )
    code, _, err = run(capsys, "cohort", str(spec), "--out", str(tmp_path / "ward"), "--quiet",
                       "--workers", "1")  # fmt: skip
    assert code == 0, err
    assert (tmp_path / "ward" / "cohort.csv").exists()


def test_the_text_and_the_report_say_the_estimates(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    report = tmp_path / "twin.html"
    code, out, _ = run(capsys, "fit", str(SAMPLE), "--fit", "stiffness,damping", "--scenario",
                       "recovering-patient", "--report", str(report))  # fmt: skip
    assert code == 0
    fit = rd.fit_twin(SAMPLE, fit="stiffness,damping", config=rd.make_config("recovering-patient"))
    stiff = fit.estimate("stiffness")
    line = next(x for x in out.splitlines() if x.startswith("limb.stiffness"))
    assert line.split()[1:3] == [f"{stiff.value:.4g}", f"{stiff.se:.3g}"]
    page = html.unescape(report.read_text(encoding="utf-8"))
    row = re.search(r"<td class=\"l\">limb.stiffness</td><td>(.*?)</td><td>(.*?)</td>", page)
    assert row is not None and row.groups() == (f"{stiff.value:.4g}", f"{stiff.se:.3g}")
    assert "Residuals over the session" in page and "joint 1" in page
    # the recovery schedule and the spasm of the config are the fixed parts: K and B fit well
    assert stiff.value == pytest.approx(30.0, rel=0.02) and min(fit.stats.r2) > 0.99


def test_what_to_fit_is_named_or_refused_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert parse_fit_keys("limb.damping, rest") == ("damping", "rest1", "rest2")
    assert parse_fit_keys("all") == ("stiffness", "damping", "rom", "effort", "rest1", "rest2")
    assert refused(capsys, "fit", str(SAMPLE), "--fit", "stifness") == (
        "rehab-dashboard: error: --fit: 'stifness' is not a limb parameter; allowed: stiffness, "
        "damping, rom, effort, rest1, rest2, rest (both joints) or all"
    )


def test_a_constant_target_cannot_tell_effort_from_rest_posture_and_says_so() -> None:
    cfg = rd.make_config("paper-constant-force").with_overrides(
        {"limb.recovery": 0.5, "session.iterations": 3}
    )
    fit = fit_twin(synthetic_recording(cfg, seed=2), Config(), keys="all")
    assert "effort" not in fit.identifiable and "rest1" not in fit.identifiable
    assert any(
        w.startswith("effort cannot be told from this recording")
        and "the target never changes (2 N·m)" in w
        for w in fit.warnings
    ), fit.warnings


# -- bad recordings --------------------------------------------------------------------------------
def _csv(path: Path, rows: list[str]) -> str:
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return str(path)


def test_bad_recordings_are_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    t = (np.arange(300) * 0.01).tolist()
    s = [math.sin(2 * math.pi * x) for x in t]
    c = [math.cos(2 * math.pi * x) for x in t]
    good = [
        f"{a!r},{b!r},{d!r},{0.5 * b!r},{0.5 * d!r},2,2" for a, b, d in zip(t, s, c, strict=True)
    ]
    head = "t,q1,q2,F1,F2,Fkd1,Fkd2"
    short = _csv(tmp_path / "short.csv", [head, *good[:30]])
    assert refused(capsys, "fit", short).endswith(
        "short.csv: 30 samples; a fit of 4 parameters needs at least 50"
    )
    still = _csv(tmp_path / "still.csv", [head] + [f"{a!r},0.3,1,0.5,0.5,2,2" for a in t])
    assert refused(capsys, "fit", still).endswith(
        "still.csv: q1 and q2 never change (the arm did not move); a fit needs the exercise's "
        "movement"
    )
    flat = _csv(
        tmp_path / "flat.csv", [head] + [r.rsplit(",", 4)[0] + ",0.5,0.5,2,2" for r in good]
    )
    assert "F1 and F2 never change (0.5, 0.5 N·m throughout)" in refused(capsys, "fit", flat)
    nan = _csv(tmp_path / "nan.csv", [head, *good[:100], "1.0,nan,1,0.5,0.5,2,2", *good[101:]])
    assert "nan.csv: line 102, column 'q1'" in refused(capsys, "fit", nan)
    # the sample in degrees, its header's units dropped: angles read as radians
    lines = SAMPLE.read_text(encoding="utf-8").splitlines()
    bare = [re.sub(r" \[[^]]*\]", "", lines[0]), *lines[1:]]
    deg = _csv(tmp_path / "deg.csv", bare)
    assert refused(capsys, "fit", deg) == (
        "rehab-dashboard: error: deg.csv: line 1177: q1 = -56.48 rad is outside the exercise's "
        "range; allowed: within ±3.142 rad (q_d spans ±1 rad) (angles in degrees read as "
        "radians? state the unit in the header (q1 [deg]) or --angle-unit deg)"
    )
    # a log in radians read as degrees
    rad = _csv(tmp_path / "rad.csv", ["t,q1,q2,F1,F2,Fkd1,Fkd2", *good])
    assert "q1 moves through 0.0349 rad where the exercise moves through 2 rad" in refused(
        capsys, "fit", rad, "--angle-unit", "deg"
    )
    # speeds in deg/s labelled rad/s
    speeds = [head.replace("Fkd1", "qdot1,qdot2,Fkd1")]
    for a, b, d in zip(t, s, c, strict=True):
        w1, w2 = math.degrees(2 * math.pi * d), math.degrees(-2 * math.pi * b)
        speeds.append(f"{a!r},{b!r},{d!r},{0.5 * b!r},{0.5 * d!r},{w1!r},{w2!r},2,2")
    wrong = _csv(tmp_path / "speeds.csv", speeds)
    assert (
        "qdot1 is 57.3× the rate of change of q1; allowed: 0.5–2× (speeds in the wrong unit?"
        in (refused(capsys, "fit", wrong))
    )
    with pytest.raises(TwinError, match=r"^x: line 3: q2 is nan; allowed: finite numbers$"):
        rec = read_recording(short)
        rep = rec.repetitions[0]
        q = rep.q.copy()
        q[1, 1] = math.nan
        bad = Recording(rec.source.replace("short.csv", "x"), "", {}, True,
                        (type(rep)(1, rep.t, q, rep.qdot, rep.F, rep.Fkd, 2),) * 5)  # fmt: skip
        fit_twin(bad, Config())
