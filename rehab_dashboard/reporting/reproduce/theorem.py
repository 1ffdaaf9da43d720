"""The claims of the paper's theorem (section 2.2.3): E_k does not grow, and the law as printed
converges."""

from __future__ import annotations

import itertools

import numpy as np

from rehab_dashboard.core.simulation import SessionResult
from rehab_dashboard.reporting.reproduce.verdicts import (
    EARLY,
    FALLS_TO,
    MONOTONE_RTOL,
    NOT_REPRODUCED,
    REPRODUCED,
    Claim,
    energy_share,
    k_last,
    last_value,
    series,
    start_error,
    verdict_of,
)

__all__ = ["energy", "printed_law"]


def energy(res: SessionResult, case: str, figures: str) -> Claim:
    """The theorem (section 2.2.3): E_k does not grow with k, for ``case`` (constant, variable)."""
    run = res.ilic
    e = run.metric("energy")
    grows = [
        (int(run.metrics[i + 1].k), float(e[i]), float(e[i + 1]))
        for i in range(len(e) - 1)
        if e[i + 1] > (1.0 + MONOTONE_RTOL) * e[i]
    ]
    monotone = not grows  # the claim's one test, as its tolerance states it
    k = k_last(run)
    reason = ""
    if not monotone:
        kg, before, after = grows[0]
        share = energy_share(res, run, kg, EARLY)
        v, vd = start_error(res)
        reason = (
            f"E_k grows from {before:.1f} to {after:.1f} at k = {kg}"
            + (f" (and at k = {', '.join(str(g[0]) for g in grows[1:])})" if len(grows) > 1 else "")
            + (f", although E_{k} = {e[-1]:.1f} is below E_1 = {e[0]:.1f}" if e[-1] < e[0] else "")
            + f"; {share:.0%} of E_{kg} is accumulated in the first {EARLY:g} s. "
            + (
                f"Every iteration starts at q̇1(0) = {v:.3f} rad/s, off q̇_d1(0) = {vd:.3f} "
                "rad/s: an initial-state error that no learning removes, so E_k cannot fall "
                "below it and the theorem's resetting condition does not hold."
                if abs(v - vd) > 1e-9
                else "The start is on the desired speed; the growth is not an initial-state error."
            )
        )
    return Claim(
        key=f"energy_{case}",
        figures=f"theorem (section 2.2.3), {figures}",
        quantity=f"{case} force: E_k = ∫ ½(wᵀK_P w + ẇᵀMẇ) dt does not grow with k",
        paper="the Lyapunov-like sequence V_k decreases monotonically",
        measured=f"E_k [mixed (eq. 3)] {series(e, '.4g')} (k = 1 → {k})",
        tolerance=f"E_(k+1) ≤ E_k at every k (relative {MONOTONE_RTOL:g})",
        verdict=REPRODUCED if monotone else NOT_REPRODUCED,
        reason=reason,
        values={
            "k": k,
            "energy": [float(x) for x in e],
            "monotone": monotone,
            "grows_at": [g[0] for g in grows],
        },
    )


def printed_law(p: SessionResult, good: SessionResult) -> Claim:
    """The theorem (section 2.2.3) for the law as printed (eqs. 5–6), beside the recommended one."""
    run = p.ilic
    rms = run.metric("force_rms")
    sigma = [float(np.max(it.trace.sigma)) for it in run.iterations]
    peak = run.metric("peak_torque")
    chatter = run.metric("chatter")
    good_chatter = last_value(good.ilic, "chatter")
    converges = not run.diverged and bool(rms[-1] <= FALLS_TO * rms[0])
    never_grows = bool(np.all(np.diff(rms[1:]) <= 0))  # every k from 2 on
    falls = not run.diverged and bool(rms[-1] < rms[0]) and never_grows
    k_last = len(run.iterations)
    sigma_grows = all(b > a for a, b in itertools.pairwise(sigma))
    grows_at = [int(run.metrics[i + 1].k) for i in range(1, len(rms) - 1) if rms[i + 1] > rms[i]]
    reasons = []
    if sigma_grows:
        reasons.append(
            f"As printed, σ̂ grows at every iteration ({sigma[0]:.0f} → {sigma[-1]:.0f})."
        )
    if good_chatter:
        reasons.append(
            f"The switching chatters: {chatter[-1]:.0f} N·m per control step at k = {k_last}, "
            f"{chatter[-1] / good_chatter:.0f} × the recommended law's."
        )
    reasons.append(f"Peak |τ| climbs from {peak[0]:.0f} to {peak[-1]:.0f} N·m.")
    if grows_at:
        reasons.append(f"The force error grows at k = {', '.join(map(str, grows_at))}.")
    return Claim(
        key="printed_law",
        figures="theorem (section 2.2.3)",
        quantity="the law as printed (eqs. 5–6: φ = sgn, s = ẇ) converges",
        paper="lim w = ẇ = 0 and q̃ → 0 as k → ∞",
        measured=(
            f"force error RMS {rms[0]:.3f} → {rms[-1]:.3f} N·m, max σ̂ {sigma[0]:.0f} → "
            f"{sigma[-1]:.0f}, peak |τ| {peak[0]:.0f} → {peak[-1]:.0f} N·m (k = 1 → {k_last})"
            + (f"; diverged at k = {run.diverged_at}" if run.diverged else "")
        ),
        tolerance=f"k = {k_last} at most {FALLS_TO:g} × k = 1 and the error never grows from k = 2",
        verdict=verdict_of(converges, falls),
        reason="" if converges and falls else " ".join(reasons),
        values={
            "force_rms": [float(x) for x in rms],
            "sigma_max": sigma,
            "peak_torque": [float(x) for x in peak],
            "chatter": [float(x) for x in chatter],
            "error_grows_at": grows_at,
        },
    )
