"""A recording in the player, headless: what the player, the plots and the 3D view get from a
recording is what was recorded, labelled as a recording."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import rehab_dashboard as rd
from rehab_dashboard.core.simulation import run_session
from rehab_dashboard.dashboard.panel.controls import runs_shown
from rehab_dashboard.dashboard.panel.summary import recording_summary_html, result_line
from rehab_dashboard.dashboard.scene.arm import motion_from_traces
from rehab_dashboard.library.compare import compare
from rehab_dashboard.library.evaluation import next_amplitude
from rehab_dashboard.library.importer import write_recording_csv
from rehab_dashboard.library.io import session_from_bytes, session_from_result
from rehab_dashboard.library.replay import (
    RECORDED,
    fkd_label,
    is_recording,
    judged_run,
    play_recording,
)
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.store import StoreError
from rehab_dashboard.reporting.figures import CHARTS, envelope, trace_data, trace_heading
from rehab_dashboard.reporting.figures import trace_options as options_of
from rehab_dashboard.reporting.figures.convergence import (
    CONVERGENCE_CHARTS,
    convergence_data,
    convergence_extras,
    convergence_options,
)

SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "clinic-sample.csv"
EVERY = 10**6
"""More points than any repetition has: the charts' data unreduced."""


def _columns(path: Path) -> dict[str, np.ndarray]:
    """The sample's columns read here, by name (header text before the unit), as numbers."""
    with path.open(encoding="utf-8") as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    data = np.array(rows[1:], dtype=float)
    return {n: data[:, i] for i, n in enumerate(names)}


@pytest.fixture(scope="module")
def sample() -> tuple[rd.SessionResult, object]:
    saved, _ = rd.import_recording(SAMPLE)
    return play_recording(saved), saved


def test_the_player_gets_the_recorded_q_f_and_fkd_unchanged(sample: tuple) -> None:
    shown, saved = sample
    cols = _columns(SAMPLE)
    reps = saved.recording.repetitions
    assert len(shown.runs[RECORDED].iterations) == len(reps) == 12
    assert shown.config.session.iterations == 12  # the slider's range
    for rep, it in zip(reps, shown.runs[RECORDED].iterations, strict=True):
        rows = cols["repetition"] == rep.k
        q_file = np.column_stack([cols["q1"][rows], cols["q2"][rows]]) * math.pi / 180.0  # deg
        f_file = np.column_stack([cols["F1"][rows], cols["F2"][rows]])
        fkd_file = np.column_stack([cols["Fkd1"][rows], cols["Fkd2"][rows]])
        tr = it.trace
        np.testing.assert_allclose(tr.q, q_file, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(tr.F, f_file)  # N·m in the file: the same numbers
        np.testing.assert_array_equal(tr.Fkd, fkd_file)
        assert tr.q is rep.q and tr.F is rep.F and tr.Fkd is rep.Fkd  # the recording's arrays
        # the 3D view: the arm along q, the arcs from F and their colour from F_kd − F
        motion = motion_from_traces(tr, None, shown.config, it.k, spasm=False)
        np.testing.assert_array_equal(motion.q, rep.q)
        np.testing.assert_array_equal(motion.F, rep.F)
        np.testing.assert_array_equal(motion.Fkd, rep.Fkd)
        # the plots: F and F_kd of both joints, every sample, at the recorded times
        for j in (1, 2):
            x, f, fkd, _now = trace_data(shown, it.k, CHARTS[0], (RECORDED,), j, max_points=EVERY)
            np.testing.assert_array_equal(x, rep.t)
            np.testing.assert_array_equal(f, rep.F[:, j - 1])
            np.testing.assert_array_equal(fkd, rep.Fkd[:, j - 1])
            x, err, _now = trace_data(shown, it.k, CHARTS[2], (RECORDED,), j, max_points=EVERY)
            np.testing.assert_array_equal(err, tr.qd[:, j - 1] - rep.q[:, j - 1])


def test_a_session_file_round_trip_plays_the_same_bits(sample: tuple) -> None:
    shown, saved = sample
    again = play_recording(session_from_bytes(saved.to_json().encode()))
    for a, b in zip(shown.runs[RECORDED].iterations, again.runs[RECORDED].iterations, strict=True):
        for name in ("t", "q", "qdot", "F", "Fkd"):
            np.testing.assert_array_equal(getattr(a.trace, name), getattr(b.trace, name))
        assert a.metrics == b.metrics


def test_its_measures_are_the_one_evaluation(sample: tuple) -> None:
    shown, saved = sample
    assert [m for m in shown.runs[RECORDED].metrics] == saved.result().runs[RECORDED].metrics
    assert judged_run(shown) is shown.runs[RECORDED]
    assert is_recording(shown) and not is_recording(None)


def test_the_labels_say_recording(sample: tuple) -> None:
    shown, _ = sample
    runs = runs_shown(shown, "both")
    assert runs == (RECORDED,)  # whatever Controller ▸ Show says
    assert shown.status_line() == (
        "recording 'clinic-sample': 12 repetitions from clinic-sample.csv, played as recorded "
        "(no controller was simulated)"
    )
    assert trace_heading(shown, 8, runs) == "recording 'clinic-sample': repetition k = 8 of 12"
    titles = [options_of(c, runs, 1, target=fkd_label(shown))["title"] for c in CHARTS]
    assert titles == [
        "recording: interaction torque F; target F_kd - - · joint 1 (shoulder)",
        "recording: robot torque τ (not recorded) · joint 1 (shoulder)",
        "recording: position error q_d − q · joint 1 (shoulder)",
        "recording: joint speed q̇; desired q̇_d - - · joint 1 (shoulder)",
    ]
    f_series = options_of(CHARTS[0], runs, 1, target=fkd_label(shown))["series"]
    assert [s["label"] for s in f_series] == ["t [s]", "recorded", "F_kd in the file", "now"]
    tau = options_of(CHARTS[1], runs, 1)["series"]
    assert [s.get("show", True) for s in tau] == [True, False, True]  # no τ in a log: hidden
    every = [str(o) for c in CONVERGENCE_CHARTS for o in convergence_options(c, runs)["series"]]
    assert not any("ILIC" in s or "traditional" in s for s in every)
    line = result_line(shown, shown.config)
    assert "recording clinic-sample" in line and "Fkd1/Fkd2 columns" in line


def test_the_evaluation_over_the_repetitions_is_charted(sample: tuple) -> None:
    shown, _ = sample
    run = shown.runs[RECORDED]
    by_title = {c.title: c for c in CONVERGENCE_CHARTS}
    eps = by_title["target change ε (eq. 7)"]
    k, values, _now = convergence_data(shown, eps, (RECORDED,))
    np.testing.assert_array_equal(k, np.arange(1, 13))
    np.testing.assert_array_equal(values, run.metric("epsilon"))
    ttr = convergence_data(shown, by_title["TTR; hand path ratio - -"], (RECORDED,))
    np.testing.assert_array_equal(ttr[1], run.metric("ttr"))


def test_the_card_reads_the_repetition(sample: tuple) -> None:
    shown, _ = sample
    m = shown.runs[RECORDED].iterations[11].metrics
    card = recording_summary_html(shown, 12)
    assert "Repetition 12 of 12 · recording &#x27;clinic-sample&#x27;" in card
    assert f"<td style='padding:1px 6px;text-align:right;white-space:nowrap'>{m.ttr:.3f}" in card
    assert f"next target after repetition 12: <b>{next_amplitude(m):.3f} N·m</b>" in card
    assert "no safety verdict" in card and "ILIC" not in card


def test_a_recording_says_no_spasm_whatever_its_config(tmp_path: Path) -> None:
    cfg = scenario_config("recovering-patient")  # a spasm at iteration 8
    run = run_session(cfg.with_overrides({"session.iterations": 8})).ilic
    log = write_recording_csv(run, tmp_path / "log.csv")
    saved, _ = rd.import_recording(log, config=cfg)
    assert saved.config.limb.spasm_iteration == 8
    shown = play_recording(saved)
    assert convergence_extras(shown).spasm is None
    assert "spasm" not in trace_heading(shown, 8, (RECORDED,))


def test_a_log_without_fkd_shows_the_stated_target(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    cols = _columns(SAMPLE)
    keep = ["t", "q1", "q2", "F1", "F2", "repetition"]
    units = {"t": "s", "q1": "deg", "q2": "deg", "F1": "N·m", "F2": "N·m", "repetition": ""}
    with path.open("w", encoding="utf-8", newline="") as f:
        w = csv.writer(f)
        w.writerow([f"{n} [{units[n]}]" if units[n] else n for n in keep])
        for i in range(cols["t"].size):
            w.writerow([repr(float(cols[n][i])) if n != "repetition" else int(cols[n][i])
                        for n in keep])  # fmt: skip
    saved, result = rd.import_recording(path, target="constant", amplitude=2.0)
    shown = play_recording(saved)
    assert fkd_label(shown) == "F_kd stated"
    assert "target stated for this log" in shown.judged_by()
    for it, m in zip(shown.runs[RECORDED].iterations, result.runs[RECORDED].metrics, strict=True):
        np.testing.assert_array_equal(it.trace.Fkd, np.full_like(it.trace.F, m.target_amplitude))


def test_a_one_kilohertz_recording_draws_without_torque(tmp_path: Path) -> None:
    run = run_session(scenario_config("paper-variable-force")).ilic
    saved, _ = rd.import_recording(write_recording_csv(run, tmp_path / "log.csv"))
    shown = play_recording(saved)
    assert shown.runs[RECORDED].iterations[0].trace.t.size == 1000  # reduced to 300 points
    x, tau, _now = trace_data(shown, 1, CHARTS[1], (RECORDED,), 1)
    assert x.size == 300 and np.isnan(tau).all()
    x, f, _fkd, _now = trace_data(shown, 1, CHARTS[0], (RECORDED,), 1)
    ys = envelope(run.iterations[0].trace.t, [run.iterations[0].trace.F[:, 0]])[1][0]
    np.testing.assert_array_equal(f, ys)  # the recorded F, as a simulation's would be drawn


def test_envelope_keeps_a_bucket_of_nan_nan() -> None:
    t = np.linspace(0.0, 1.0, 1000)
    y = np.sin(t)
    y[:500] = np.nan
    _, (out,) = envelope(t, [y], 100)  # 50 buckets of 20 samples, two points each
    assert np.isnan(out[:50]).all() and np.isfinite(out[50:]).all()
    assert float(np.nanmax(out)) == float(np.nanmax(y))


def test_a_simulation_is_not_played_back() -> None:
    saved = session_from_result(run_session(scenario_config("paper-variable-force")), "sim")
    with pytest.raises(StoreError, match="'sim' is a simulated session, not a recording"):
        play_recording(saved)
    assert runs_shown(saved.result(), "ILIC") == ("ilic",)


def test_it_compares_with_a_simulation_and_with_another_recording(
    sample: tuple, tmp_path: Path
) -> None:
    shown, _ = sample
    sim = run_session(scenario_config("recovering-patient"))
    cmp = compare("clinic", shown, "simulated", sim, iteration=8)
    assert [(p.a_run, p.b_run) for p in cmp.pairs] == [(RECORDED, "ilic")]
    assert cmp.pairs[0].trace_a is shown.runs[RECORDED].iterations[7].trace
    other, _ = rd.import_recording(write_recording_csv(sim.ilic, tmp_path / "other.csv"))
    two = compare("clinic", shown, "other", play_recording(other), iteration=3)
    assert [(p.a_run, p.b_run) for p in two.pairs] == [(RECORDED, RECORDED)]
    np.testing.assert_array_equal(two.pairs[0].trace_b.F, sim.ilic.iterations[2].trace.F)
