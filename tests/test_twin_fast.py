"""The patient twin on small recordings: three repetitions of known patients, recovered values,
standard errors against a plain computation, the refusals and the words a user reads, and the
report's rows and figures. Every test here is quick (the long recordings are in test_twin.py)."""

from __future__ import annotations

import dataclasses
import html
import math
import re

import numpy as np
import pytest
from scipy.optimize import least_squares

from rehab_dashboard.core.config import Config
from rehab_dashboard.library.recorded_target import recorded_target
from rehab_dashboard.library.recording import RecordedRepetition, Recording
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.library.twin import TwinFit, fit_twin
from rehab_dashboard.library.twin_checks import TwinError, check_for_fit
from rehab_dashboard.library.twin_model import model_torque, prepare
from rehab_dashboard.library.twin_start import initial_guess
from rehab_dashboard.library.twin_synth import synthetic_case, synthetic_recording
from rehab_dashboard.reporting.twin_report import twin_html

KEYS = ("stiffness", "damping", "rom", "effort")


def _patient(**overrides: object) -> Config:
    """A patient on the sinusoidal exercise: K = 30, B = 0.5, three repetitions."""
    values: dict[str, object] = {
        "limb.stiffness": 30.0, "limb.damping": 0.5, "session.iterations": 3,
        "disturbance.amplitude": 1.0, "sensing.encoder_noise": 1e-3,
    }  # fmt: skip
    return scenario_config("paper-variable-force").with_overrides(values | overrides)


@pytest.fixture(scope="module")
def known() -> tuple[Config, Recording, dict[str, float]]:
    """Case 2 of the benchmark, three repetitions: recovery 0.6, a sinusoidal target."""
    return synthetic_case(2, repetitions=3)


@pytest.fixture(scope="module")
def recovering() -> tuple[Recording, TwinFit]:
    """Recovery rising from 0.3 to 0.9 over three repetitions, a spasm in the second (0.3 s to
    0.7 s, gain 3), fitted per repetition."""
    cfg = _patient(**{"limb.recovery": 0.3, "limb.recovery_end": 0.9, "limb.spasm_iteration": 2})
    rec = synthetic_recording(cfg, seed=5)
    return rec, fit_twin(rec, Config(), per_repetition=True)


def _with_torque(rec: Recording, extra: list[np.ndarray]) -> Recording:
    reps = tuple(
        dataclasses.replace(r, F=r.F + e) for r, e in zip(rec.repetitions, extra, strict=True)
    )
    return dataclasses.replace(rec, repetitions=reps)


def _ar1(rng: np.random.Generator, n: int, rho: float, sd: float) -> np.ndarray:
    """Noise of standard deviation ``sd`` that correlates from sample to sample by ``rho``."""
    e = rng.normal(0.0, sd * math.sqrt(1.0 - rho**2), n)
    x = np.empty(n)
    x[0] = rng.normal(0.0, sd)
    for i in range(1, n):
        x[i] = rho * x[i - 1] + e[i]
    return x


# -- known values ----------------------------------------------------------------------------------
def test_three_repetitions_give_back_the_patients_values(
    known: tuple[Config, Recording, dict[str, float]],
) -> None:
    _, rec, truth = known
    fit = fit_twin(rec, Config())
    assert set(fit.identifiable) == set(KEYS), fit.warnings
    for k in KEYS:
        e = fit.estimate(k)
        assert abs(e.value - truth[k]) < 4 * e.se + 1e-3 * truth[k], (k, e, truth[k])
        assert getattr(fit.config.limb, k) == e.value


def test_the_linear_start_is_exact_on_a_recording_the_model_made(
    known: tuple[Config, Recording, dict[str, float]],
) -> None:
    """Without noise F is the model's, so the start from its linear parts is the patient."""
    cfg, _, truth = known
    clean = synthetic_recording(cfg, seed=1, angle_noise=0.0, speed_noise=0.0, torque_noise=0.0)
    reps = prepare(clean, Config(), recorded_target(clean, Config()))
    base = np.array([getattr(reps[0].limb, k) for k in KEYS])  # the config's: 30, 0.5, 1, 1
    start = initial_guess(reps, KEYS, base, np.ones(2))
    np.testing.assert_allclose(start, [truth[k] for k in KEYS], rtol=1e-6)


def test_range_of_motion_and_effort_alone_are_fitted_with_the_limb_given(
    known: tuple[Config, Recording, dict[str, float]],
) -> None:
    _, rec, truth = known
    given = Config().with_overrides(
        {"limb.stiffness": truth["stiffness"], "limb.damping": truth["damping"]}
    )
    fit = fit_twin(rec, given, keys="rom,effort")
    assert fit.keys == ("rom", "effort")
    for k in ("rom", "effort"):
        assert fit.estimate(k).value == pytest.approx(truth[k], abs=5e-3)


def test_standard_errors_are_those_of_the_weighted_least_squares(
    known: tuple[Config, Recording, dict[str, float]],
) -> None:
    """The torque sensor ten times noisier on joint 2, its noise correlated in time: each
    standard error is √(s² (JᵀJ)⁻¹ (1 + ρ)/(1 − ρ)) of the residuals weighted by 1/σ_joint, with
    J by central differences, and R² is 1 − SS_res/SS_tot of each joint, written here plainly."""
    _, rec, _ = known
    rng = np.random.default_rng(7)
    noise = [
        np.stack([_ar1(rng, r.t.size, 0.98, 0.01), _ar1(rng, r.t.size, 0.98, 0.1)], axis=1)
        for r in rec.repetitions
    ]
    noisy = _with_torque(rec, noise)
    fit = fit_twin(noisy, Config())
    reps = prepare(noisy, Config(), recorded_target(noisy, Config()))
    p = len(KEYS)

    def misfit(x: np.ndarray, weights: np.ndarray) -> np.ndarray:
        return np.concatenate([((model_torque(r, KEYS, x) - r.F) * weights).ravel() for r in reps])

    start = fit.stats.x * 1.05
    first = least_squares(misfit, start, args=(np.ones(2),), method="lm", xtol=1e-12).x
    res = np.concatenate([model_torque(r, KEYS, first) - r.F for r in reps])
    sigma = np.sqrt(np.sum(res**2, axis=0) / (res.shape[0] - p / 2))  # σ_j: the unweighted fit's
    assert sigma[1] > 3 * sigma[0]
    x = least_squares(misfit, first, args=(1 / sigma,), method="lm", xtol=1e-12).x
    np.testing.assert_allclose(fit.stats.x, x, rtol=1e-5)
    res = [model_torque(r, KEYS, x) - r.F for r in reps]
    rows, wres = [], []
    for r, e in zip(reps, res, strict=True):
        cols = []
        for j in range(p):
            h = np.zeros(p)
            h[j] = 1e-5 * max(abs(x[j]), 1.0)
            cols.append((model_torque(r, KEYS, x + h) - model_torque(r, KEYS, x - h)) / (2 * h[j]))
        rows.append((np.stack(cols, axis=-1) / sigma[None, :, None]).reshape(-1, p))
        wres.append(e / sigma)
    jac = np.concatenate(rows)
    s2 = sum(float(np.sum(w**2)) for w in wres) / (jac.shape[0] - p)
    rho = np.mean(
        [
            sum(float(np.sum(w[1:, j] * w[:-1, j])) for w in wres)
            / sum(float(np.sum(w[:, j] ** 2)) for w in wres)
            for j in range(2)
        ]
    )
    assert 0.3 < rho < 0.99  # the residuals do correlate: the widening matters
    cov = s2 * (1 + rho) / (1 - rho) * np.linalg.inv(jac.T @ jac)
    se = np.sqrt(np.diag(cov))
    np.testing.assert_allclose([e.se for e in fit.stats.estimates], se, rtol=0.02)
    allres, allF = np.concatenate(res), np.concatenate([r.F for r in reps])
    for j in range(2):
        r2 = 1 - np.sum(allres[:, j] ** 2) / np.sum((allF[:, j] - np.mean(allF[:, j])) ** 2)
        assert 1 - fit.stats.r2[j] == pytest.approx(1 - r2, rel=1e-6)
        assert fit.stats.rms[j] == pytest.approx(math.sqrt(np.mean(allres[:, j] ** 2)), rel=1e-9)


def test_a_rising_recovery_over_three_repetitions_becomes_the_twins_schedule(
    recovering: tuple[Recording, TwinFit],
) -> None:
    _, fit = recovering
    limb = fit.config.limb
    assert (limb.recovery, limb.recovery_end) == pytest.approx((0.3, 0.9), abs=0.01)
    assert any(
        n.startswith("the repetitions' range of motion and effort follow") for n in fit.notes
    )


def test_the_spasm_of_one_repetition_in_three_is_found(
    recovering: tuple[Recording, TwinFit],
) -> None:
    _, fit = recovering
    (burst,) = fit.bursts
    assert burst.k == 2
    assert burst.start == pytest.approx(0.3, abs=0.03)
    assert burst.start + burst.duration == pytest.approx(0.7, abs=0.03)
    assert burst.gain == pytest.approx(3.0, abs=0.15)
    assert (fit.config.limb.spasm_iteration, fit.config.limb.spasm_gain) == (2, burst.gain)


def test_a_repetition_fitted_far_worse_than_the_others_is_named() -> None:
    rec = synthetic_recording(_patient(**{"limb.recovery": 0.6, "limb.spasm_iteration": 2}))
    fit = fit_twin(rec, Config())
    (words,) = [w for w in fit.warnings if w.startswith("repetition ")]
    assert words.startswith("repetition 2 fits worse than the others (RMS residual ")
    assert words.endswith("a spasm perhaps; --per-repetition says where")


def test_the_twin_sets_range_of_motion_and_effort_instead_of_the_configs_recovery(
    known: tuple[Config, Recording, dict[str, float]],
) -> None:
    cfg, rec, _ = known  # the patient's own config: recovery 0.6
    fit = fit_twin(rec, cfg)
    limb = fit.config.limb
    assert limb.recovery is None and limb.recovery_end is None
    assert (limb.rom, limb.effort) == (fit.estimate("rom").value, fit.estimate("effort").value)
    assert "the config's recovery level is cleared: rom and effort are set directly" in fit.notes
    plain = fit_twin(rec, Config())  # no recovery level to clear
    assert not any("recovery level is cleared" in n for n in plain.notes)


def test_a_fit_cannot_be_changed_after_it_is_made(
    known: tuple[Config, Recording, dict[str, float]],
) -> None:
    fit = fit_twin(known[1], Config())
    with pytest.raises(dataclasses.FrozenInstanceError):
        fit.config = Config()  # type: ignore[misc]


# -- the words ---------------------------------------------------------------------------------
def test_a_damping_the_noise_hides_is_said_without_a_reason_it_does_not_have() -> None:
    """Recovery 1 (range of motion 1) and a torque sensor noisy to 1 N·m: the damping's interval
    is wider than it; the range of motion is no reason (it matters only for the rest posture)."""
    rec = synthetic_recording(_patient(**{"limb.recovery": 1.0}), seed=3, torque_noise=1.0)
    fit = fit_twin(rec, Config(), keys="stiffness,damping,rom")
    e = fit.estimate("damping")
    assert fit.estimate("rom").value == pytest.approx(1.0, abs=0.01)
    assert min(fit.stats.r2) > 0.9
    assert (
        f"damping cannot be told from this recording: its 95 % interval, {e.low:.4g} to "
        f"{e.high:.4g} N·m·s/rad, is wider than the value itself"
    ) in fit.warnings


def test_a_noise_pull_under_a_ten_thousandth_of_the_value_is_no_warning() -> None:
    """Six repetitions of a patient the robot hardly deflects: the encoders' noise pulls the
    range of motion by more than half its (tiny) standard error, but by far less than 10⁻⁴ of
    it, so the range of motion is told."""
    cfg = _patient(**{"limb.recovery": 1.0, "sensing.encoder_noise": 5e-4, "session.iterations": 6})
    fit = fit_twin(synthetic_recording(cfg, seed=3), Config(), keys="stiffness,damping,rom")
    e, pull = fit.estimate("rom"), abs(fit.stats.noise_bias[2])
    assert 0.5 * e.se < pull < 0.5e-4 * e.value and pull > 1e-5  # the case the rule is about
    assert "rom" in fit.identifiable
    assert not any(w.startswith("range of motion") for w in fit.warnings), fit.warnings


# -- refusals ----------------------------------------------------------------------------------
def _recording(
    q: list[np.ndarray], *, dt: float = 0.01, qdot: list[np.ndarray] | None = None
) -> Recording:
    """Repetitions with the angles ``q`` ``(n, 2)`` each, a torque that changes, speeds the rate
    of change of q unless given; rows numbered as a CSV file's (header on line 1)."""
    reps, row = [], 2
    for i, qi in enumerate(q):
        t = np.arange(qi.shape[0]) * dt
        speed = np.gradient(qi, t, axis=0) if qdot is None else qdot[i]
        force = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)], axis=1)
        reps.append(RecordedRepetition(i + 1, t, qi, speed, force, None, row))
        row += t.size
    return Recording("log.csv", "", {}, True, tuple(reps))


def _sweep(n: int, amplitude: float) -> np.ndarray:
    s = np.sin(2 * np.pi * np.arange(n) / n)
    return np.stack([amplitude * s, amplitude * s], axis=1)


def test_angles_in_degrees_read_as_radians_get_the_hint_only_when_it_would_help() -> None:
    """A peak under 180 (degrees) would be within ±π rad: the hint says so; a peak over 180 would
    be outside in radians too, so no hint."""
    with pytest.raises(TwinError, match=r"\(angles in degrees read as radians\? state the unit"):
        check_for_fit(_recording([_sweep(100, 179.5)] * 2), ("stiffness",))
    with pytest.raises(TwinError) as over:
        check_for_fit(_recording([_sweep(100, 180.5)] * 2), ("stiffness",))
    assert str(over.value).endswith("allowed: within ±3.142 rad (q_d spans ±1 rad)")


def test_the_refusal_names_the_first_line_where_a_clipped_angle_peaks() -> None:
    """An encoder clipped at 90 (degrees read as radians) in both repetitions: the first line
    with the peak is named, the line of the file a person looks at first."""
    q = _sweep(100, 120.0).clip(-90.0, 90.0)
    rec = _recording([q, q.copy()])
    first = next(
        rep.first_row + i
        for rep in rec.repetitions
        for i in range(rep.t.size)
        if abs(rep.q[i, 0]) == 90.0
    )
    with pytest.raises(TwinError, match=rf"^log\.csv: line {first}: q1 = 90 rad is outside"):
        check_for_fit(rec, ("stiffness",))


def test_speeds_three_times_the_rate_of_the_angles_are_refused_on_a_slow_recording() -> None:
    """A slow ramp (0.1 rad/s for 2.5 s, 0.25 rad) whose speeds say 0.3 rad/s: 3× the rate."""
    t = np.arange(50) * 0.05
    q = np.stack([0.1 * t, -0.1 * t], axis=1)
    qdot = np.stack([np.full(50, 0.3), np.full(50, -0.3)], axis=1)
    rec = _recording([q], dt=0.05, qdot=[qdot])
    with pytest.raises(
        TwinError, match=r": qdot1 is 3× the rate of change of q1; allowed: 0\.5–2×$"
    ):
        check_for_fit(rec, ("stiffness",))


# -- the synthetic logger ----------------------------------------------------------------------
def test_a_synthetic_log_at_100_hz_keeps_every_tenth_sample_of_the_1_khz_run() -> None:
    cfg = _patient(**{"session.iterations": 2, "limb.recovery": 0.6})
    full = synthetic_recording(cfg)
    slow = synthetic_recording(cfg, rate_hz=100.0)
    for a, b in zip(full.repetitions, slow.repetitions, strict=True):
        np.testing.assert_allclose(b.t, a.t[::10])
        assert b.Fkd is not None and a.Fkd is not None
        np.testing.assert_allclose(b.Fkd, a.Fkd[::10])
        np.testing.assert_allclose(np.diff(b.t), 0.01, rtol=1e-9)


# -- the report --------------------------------------------------------------------------------
def test_the_report_shows_each_figure_once_and_each_joints_goodness(
    recovering: tuple[Recording, TwinFit],
) -> None:
    rec, fit = recovering
    page = html.unescape(twin_html(fit, rec))
    for caption in ("Residuals over the session", "Residuals' distribution per joint.",
                    "Estimates per repetition with their 95 % intervals."):  # fmt: skip
        assert page.count(f'<p class="cap">{caption}') == 1, caption
    assert page.count('<div class="fig">') == 4  # torques, residuals, histograms, per repetition
    table = page.split("<h2>Goodness of fit</h2>")[1].split("</table>")[0]
    rows = re.findall(r"<tr><td>(\d+)</td><td>([^<]*)</td><td>([^<]*)</td></tr>", table)
    model = np.concatenate(fit.model)
    recorded = np.concatenate([r.F for r in rec.repetitions])
    assert [r[0] for r in rows] == ["1", "2"]
    for (_, rms, r2), j in zip(rows, range(2), strict=True):
        assert float(rms) == pytest.approx(fit.stats.rms[j], rel=1e-3)
        assert float(r2) == pytest.approx(fit.stats.r2[j], abs=1e-4)
    # the twin drawn in the figures is each repetition's own fit: closer than the whole one
    assert np.sqrt(np.mean((recorded - model) ** 2)) < min(fit.stats.rms)
