"""The compiled smoothness measures against their references: the authors' SPARC code, the full
FFT, scipy's Butterworth filter and filtfilt, numpy's gradient; and LDLJ's trend over a session
read the same by every jerk estimator once the hand's motion is low-passed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import butter, filtfilt

from rehab_dashboard import run_session
from rehab_dashboard.core.config import SCENARIOS
from rehab_dashboard.core.dynamics import forward_kinematics, hand_motion, robot_array
from rehab_dashboard.core.lowpass import lowpass_coefficients, zero_lag_lowpass
from rehab_dashboard.core.smoothness import (
    LDLJ_CUTOFF_HZ,
    LDLJ_EDGE,
    ldlj,
    sparc,
    sparc_rows,
)
from rehab_dashboard.core.spectrum import GROUP, pruned_spectra, pruned_spectrum, spectrum_tables
from rehab_dashboard.library.scenarios import scenario_config


def authors_sparc(movement: np.ndarray, fs: float, padlevel: int = 4, fc: float = 10.0,
                  amp_th: float = 0.05) -> float:  # fmt: skip
    """SPARC as the reference implementation of Balasubramanian et al. (2015) computes it: the
    full FFT, normalised by its maximum, the frequency axis from 0 to fs."""
    nfft = int(pow(2, np.ceil(np.log2(len(movement))) + padlevel))
    f = np.arange(0, fs, fs / nfft)
    mf = abs(np.fft.fft(movement, nfft))
    mf = mf / max(mf)
    sel = (f <= fc).nonzero()
    f_sel, mf_sel = f[sel], mf[sel]
    inx = (mf_sel >= amp_th).nonzero()[0]
    keep = range(inx[0], inx[-1] + 1)
    f_sel, mf_sel = f_sel[keep], mf_sel[keep]
    return float(-sum(np.sqrt(pow(np.diff(f_sel) / (f_sel[-1] - f_sel[0]), 2)
                              + pow(np.diff(mf_sel), 2))))  # fmt: skip


def _session_speeds() -> list[tuple[np.ndarray, float]]:
    """Hand speeds of the named scenarios' iterations, with their sampling rate."""
    out = []
    for name in SCENARIOS:
        cfg = scenario_config(name).with_overrides({"session.iterations": 3})
        robot = robot_array(cfg.robot)
        for run in run_session(cfg).runs.values():
            for it in run.iterations:
                _, v = hand_motion(it.trace.q, it.trace.qdot, robot)
                out.append((np.sqrt((v * v).sum(axis=1)), 1.0 / cfg.session.dt))
    return out


def _profiles() -> list[tuple[np.ndarray, float]]:
    rng = np.random.default_rng(3)
    t = np.arange(0, 1.0005, 0.001)
    tau = np.clip(t, 0, 1)
    reach = 0.3 * 30 * tau**2 * (1 - tau) ** 2
    wobble = reach + 0.02 * np.abs(np.sin(2 * np.pi * 7 * t))
    noisy = np.abs(reach + 0.01 * rng.normal(size=t.size))
    slow = np.abs(rng.normal(size=500)).cumsum() / 100
    return [(reach, 1000.0), (wobble, 1000.0), (noisy, 1000.0), (slow, 50.0),
            (np.exp(-5 * np.arange(-1, 1, 0.01) ** 2), 100.0), *_session_speeds()]  # fmt: skip


def test_the_pruned_spectrum_gives_the_full_ffts_sparc_and_the_authors_code_to_1e_12() -> None:
    profiles = _profiles()
    worst = 0.0
    for v, fs in profiles:
        pruned = sparc_rows(v[None], fs, pruned=True)[0]
        full = sparc_rows(v[None], fs, pruned=False)[0]
        ref = authors_sparc(v, fs)
        assert pruned == pytest.approx(full, abs=1e-12)
        assert pruned == pytest.approx(ref, abs=1e-12)
        worst = max(worst, abs(pruned - full), abs(pruned - ref))
    assert len(profiles) > 20 and worst < 1e-12


@pytest.mark.parametrize("n", [1, 2, 3, 15, 16, 17, 31, 32, 33, 47, 64, 65, 1000, 1003])
def test_the_folded_blocks_give_the_ffts_magnitudes_at_every_length(n: int) -> None:
    """Every block, the last one short (even, odd, shorter than half a block), folds about its
    centre with the samples past the end as zeros: each bin below the cut-off is |FFT| to
    10⁻¹³ of V(0), for rows in one group and in two."""
    rng = np.random.default_rng(n)
    v = np.abs(rng.normal(size=(GROUP + 3, n))).cumsum(axis=1)
    nfft = 2 ** (int(np.ceil(np.log2(n))) + 4)
    bins = min(164, nfft // 2 + 1)
    got = pruned_spectra(v, np.arange(v.shape[0]), spectrum_tables(n, nfft, bins))
    want = np.abs(np.fft.rfft(v, nfft, axis=1))[:, :bins]
    assert np.max(np.abs(got - want) / want[:, :1]) < 1e-13
    assert np.array_equal(got[2], pruned_spectrum(v[2], spectrum_tables(n, nfft, bins)))


def test_sparc_reproduces_the_reference_codes_published_example() -> None:
    """The reference implementation's docstring: a Gaussian speed profile at 100 Hz scores
    '-1.41403'."""
    move = np.exp(-5 * pow(np.arange(-1, 1, 0.01), 2))
    assert f"{sparc(move, 100.0):.5f}" == "-1.41403"


def test_a_profile_with_negative_samples_takes_the_full_spectrums_peak() -> None:
    """The pruned spectrum's peak is V(0) only for a profile that is never negative; another
    signal's SPARC is that of the full FFT."""
    t = np.arange(1000) * 0.001
    v = np.sin(2 * np.pi * 3 * t) + 0.2
    assert sparc(v, 1000.0) == pytest.approx(authors_sparc(v, 1000.0), abs=1e-12)


@pytest.mark.parametrize(("cutoff", "fs"), [(10.0, 1000.0), (10.0, 50.0), (3.0, 100.0)])
def test_the_lowpass_is_scipys_butterworth_run_as_filtfilt_runs_it(cutoff: float,
                                                                    fs: float) -> None:  # fmt: skip
    b, a = butter(2, cutoff / (fs / 2))
    c = lowpass_coefficients(cutoff, fs)
    assert np.allclose(c, [*b, *a[1:]], rtol=0, atol=1e-14)
    rng = np.random.default_rng(1)
    for n in (5, 10, 200, 1000):
        x = np.cumsum(rng.normal(size=n)) + 3.0
        want = filtfilt(b, a, x, padlen=min(9, n - 1))
        assert np.max(np.abs(zero_lag_lowpass(x, c) - want)) < 1e-12 * np.max(np.abs(want))


def reference_ldlj(v: np.ndarray, dt: float, cutoff: float = LDLJ_CUTOFF_HZ) -> float:
    """LDLJ as documented, from scipy and numpy: filtfilt at the cut-off, numpy's gradient
    twice, the trapezoidal rule between LDLJ_EDGE from each end."""
    b, a = butter(2, cutoff / (0.5 / dt))
    smooth = filtfilt(b, a, v, axis=0)
    jerk = np.gradient(np.gradient(smooth, dt, axis=0), dt, axis=0)
    lo, hi = round(LDLJ_EDGE / dt), len(v) - 1 - round(LDLJ_EDGE / dt)
    j2 = (jerk**2).sum(axis=1)[lo : hi + 1]
    peak = np.sqrt((smooth**2).sum(axis=1))[lo : hi + 1].max()
    return -math.log(((hi - lo) * dt) ** 3 / peak**2 * np.trapezoid(j2, dx=dt))


def test_ldlj_is_the_documented_composition_of_scipy_and_numpy_to_1e_12() -> None:
    cfg = scenario_config("paper-constant-force").with_overrides({"session.iterations": 2})
    robot = robot_array(cfg.robot)
    velocities = [hand_motion(it.trace.q, it.trace.qdot, robot)[1]
                  for run in run_session(cfg).runs.values() for it in run.iterations]  # fmt: skip
    rng = np.random.default_rng(2)
    velocities.append(np.cumsum(rng.normal(size=(600, 3)), axis=0))
    for v in velocities:
        assert ldlj(v, 0.001) == pytest.approx(reference_ldlj(v, 0.001), rel=1e-12)


def _ldlj_series(jerk_of: str) -> dict[str, np.ndarray]:
    """LDLJ per iteration of every named scenario and controller, by one jerk estimator of the
    hand's motion, low-passed or not."""
    dt = 0.001
    b, a = butter(2, LDLJ_CUTOFF_HZ / (0.5 / dt))
    lo = round(LDLJ_EDGE / dt)
    out = {}
    for name in SCENARIOS:
        cfg = scenario_config(name)
        robot = robot_array(cfg.robot)
        for ctl, run in run_session(cfg).runs.items():
            values = []
            for it in run.iterations:
                _, v = hand_motion(it.trace.q, it.trace.qdot, robot)
                if jerk_of == "package":
                    values.append(it.metrics.ldlj)
                    continue
                if jerk_of.startswith("raw"):
                    vel = v
                elif jerk_of.endswith("path"):
                    _, x = forward_kinematics(it.trace.q, robot)
                    vel = np.gradient(filtfilt(b, a, x, axis=0, padlen=lo), dt, axis=0)
                else:
                    vel = filtfilt(b, a, v, axis=0)
                if jerk_of.startswith("raw gradient"):
                    jerk = np.gradient(np.gradient(vel, dt, axis=0), dt, axis=0)
                else:  # plain second differences, centred on the sample
                    jerk = np.zeros_like(vel)
                    jerk[1:-1] = np.diff(vel, 2, axis=0) / dt**2
                n = len(vel) - 1 - lo
                j2 = (jerk**2).sum(axis=1)[lo : n + 1]
                peak = np.sqrt((vel**2).sum(axis=1))[lo : n + 1].max()
                values.append(-math.log(((n - lo) * dt) ** 3 / peak**2
                                        * np.trapezoid(j2, dx=dt)))  # fmt: skip
            out[f"{name} {ctl}"] = np.array(values)
    return out


def test_low_passed_every_jerk_estimator_reads_the_same_trend() -> None:
    """Low-passed at 10 Hz, the package's LDLJ (double central differences of the velocity),
    plain second differences of the velocity and the derivatives of the low-passed hand path give
    the same k = 1 → N trend for every scenario and controller; without the low-pass, ILIC's
    trend on the variable target depends on the estimator (the disturbance, held over each 1 ms
    step, makes the true jerk a train of impulses)."""
    package = _ldlj_series("package")
    second = _ldlj_series("second differences")
    path = _ldlj_series("second differences of the path")
    assert len(package) == 2 * len(SCENARIOS)
    for key, values in package.items():
        trend = np.sign(values[-1] - values[0])
        assert trend != 0
        assert np.max(np.abs(second[key] - values)) < 1e-2, key
        assert np.max(np.abs(path[key] - values)) < 0.1, key
        assert np.sign(second[key][-1] - second[key][0]) == trend, key
        assert np.sign(path[key][-1] - path[key][0]) == trend, key
    ilic = package["paper-variable-force ilic"]
    assert ilic[-1] > ilic[0]  # smoother over the session
    raw_gradient = _ldlj_series("raw gradient")["paper-variable-force ilic"]
    raw_second = _ldlj_series("raw second differences")["paper-variable-force ilic"]
    assert np.sign(raw_gradient[-1] - raw_gradient[0]) != np.sign(raw_second[-1] - raw_second[0])


def _plain_hand_measures(q: np.ndarray, qdot: np.ndarray, robot, dt: float):
    """Speed, path length and LDLJ of one iteration by numpy and scipy alone: the links'
    directions by np.cos and np.sin at every sample, J(q) q̇, the summed step lengths, and
    :func:`reference_ldlj` of the velocity."""
    q12 = q[:, 0] + q[:, 1]
    hand = np.stack([robot.l1 * np.cos(q[:, 0]) + robot.l2 * np.cos(q12),
                     robot.l1 * np.sin(q[:, 0]) + robot.l2 * np.sin(q12)], axis=1)  # fmt: skip
    w12 = qdot[:, 0] + qdot[:, 1]
    v = np.stack([-robot.l1 * np.sin(q[:, 0]) * qdot[:, 0] - robot.l2 * np.sin(q12) * w12,
                  robot.l1 * np.cos(q[:, 0]) * qdot[:, 0] + robot.l2 * np.cos(q12) * w12],
                 axis=1)  # fmt: skip
    length = float(np.sqrt((np.diff(hand, axis=0) ** 2).sum(axis=1)).sum())
    ldlj_value = reference_ldlj(v, dt) if np.isfinite(v).all() else math.nan
    return np.sqrt((v * v).sum(axis=1)), length, ldlj_value


def test_the_hands_pass_is_numpys_kinematics_and_the_documented_ldlj() -> None:
    """:func:`hand_rows` of a stack of iterations (the rows side by side, the links' sines by
    steps between anchors) gives each row's speed, path length and LDLJ of plain numpy forward
    kinematics, scipy's filtfilt and numpy's gradient: real sessions, an arm too fast for the
    series steps (the C library's sines there), and a row with a non-finite sample."""
    from rehab_dashboard.core.smoothness import _lowpass
    from rehab_dashboard.core.smoothness_pass import hand_rows

    dt = 0.001
    c, filtered = _lowpass(dt, LDLJ_CUTOFF_HZ)
    edge = round(LDLJ_EDGE / dt)
    stacks = []
    for name in SCENARIOS:
        cfg = scenario_config(name).with_overrides({"session.iterations": 3})
        for run in run_session(cfg).runs.values():
            q = np.stack([it.trace.q for it in run.iterations])
            stacks.append((q, np.stack([it.trace.qdot for it in run.iterations])))
    robot = robot_array(scenario_config(SCENARIOS[0]).robot)
    rng = np.random.default_rng(8)
    q = np.cumsum(rng.normal(scale=0.2, size=(3, 1000, 2)), axis=1)  # steps beyond 1/32 rad
    q[2, 400, 1] = math.nan
    stacks.append((q, np.gradient(q, dt, axis=1)))
    assert (np.abs(np.diff(q[:2], axis=1)) > 1 / 32).sum() > 1000
    for q, qdot in stacks:
        speed, length, ldljs = hand_rows(q, qdot, robot, dt, c, filtered, edge)
        for r in range(len(q)):
            want_speed, want_length, want_ldlj = _plain_hand_measures(q[r], qdot[r], robot, dt)
            assert np.array_equal(np.isnan(speed[r]), np.isnan(want_speed))
            ok = ~np.isnan(want_speed)
            assert np.allclose(speed[r][ok], want_speed[ok], rtol=1e-12, atol=1e-15)
            if math.isnan(want_length):
                assert math.isnan(length[r]) and math.isnan(ldljs[r])
                continue
            assert length[r] == pytest.approx(want_length, rel=1e-12)
            assert ldljs[r] == pytest.approx(want_ldlj, rel=1e-9)
