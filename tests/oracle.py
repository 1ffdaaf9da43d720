"""The tests' independent oracle: a whole session in plain Python and numpy, one sample at a time.

Written from DESIGN.md sections 2–9 and the paper's equations, matrix by matrix, without any of
the package's model code: its own M, C, G (paper section 3), its own desired trajectory and target
(section 3), its own limb with spasm (design section 4), sensing (section 5), impedance error
(eqs. 14–15), controllers (eqs. 5–6 with the repair ladder, and eq. 1), integrators with
sub-steps (section 8), learning stop (paper section 4) and fuzzy adaptation (section 9). It reads
only the parameters of a :class:`~rehab_dashboard.core.config.Config`. The fuzzy inference is
``skfuzzy.control`` itself, built here on universes sampled like the core's (2001 and 1001
points), so the core's compiled evaluator is checked too.

The tests compare its traces (q, q̇, F, F_kd, τ, w, ẇ, σ̂, saturation), energies and amplitudes
with the compiled kernel's to 1e-9. ``benchmarks/bench_core.py`` uses it as its baseline.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from rehab_dashboard.core.config import Config

__all__ = ["OracleIteration", "oracle_session", "plain_session"]

TWO_PI = 2.0 * math.pi
LAWS = ("printed", "boundary-layer", "sliding", "recommended")
LABELS = ("NB", "NS", "ZE", "PS", "PB")


# -- robot, paper section 3 ------------------------------------------------------------------


def mass_matrix(cfg: Config, q: np.ndarray) -> np.ndarray:
    """M(q) as printed in paper section 3."""
    r = cfg.robot
    c2 = math.cos(q[1])
    m11 = r.m1 * r.lc1**2 + r.m2 * (r.l1**2 + r.lc2**2 + 2 * r.l1 * r.lc2 * c2) + r.I1 + r.I2
    m12 = r.m2 * (r.lc2**2 + r.l1 * r.lc2 * c2) + r.I2
    m22 = r.m2 * r.lc2**2 + r.I2
    return np.array([[m11, m12], [m12, m22]])


def coriolis_matrix(cfg: Config, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """C(q, q̇) of paper section 3, with c22 = 0."""
    r = cfg.robot
    h = r.m2 * r.l1 * r.lc2 * math.sin(q[1])
    return np.array([[-h * qdot[1], -h * (qdot[0] + qdot[1])], [h * qdot[0], 0.0]])


def gravity_vector(cfg: Config, q: np.ndarray) -> np.ndarray:
    """G(q) of paper section 3, gravity in the plane of motion."""
    r = cfg.robot
    g12 = r.m2 * r.lc2 * r.g * math.cos(q[0] + q[1])
    return np.array([(r.m1 * r.lc1 + r.m2 * r.l1) * r.g * math.cos(q[0]) + g12, g12])


# -- exercise, design section 3 --------------------------------------------------------------


def desired(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q_d = [sin 2πt, cos 2πt] and its two derivatives."""
    qd = np.array([math.sin(TWO_PI * t), math.cos(TWO_PI * t)])
    qd_dot = TWO_PI * np.array([math.cos(TWO_PI * t), -math.sin(TWO_PI * t)])
    return qd, qd_dot, -(TWO_PI**2) * qd


def target(cfg: Config, t: float, amplitude: float) -> tuple[float, float]:
    """(F_kd, Ḟ_kd) on both joints: constant, or amplitude · sin 2πt."""
    if cfg.exercise.target == "constant":
        return amplitude, 0.0
    return amplitude * math.sin(TWO_PI * t), amplitude * TWO_PI * math.cos(TWO_PI * t)


# -- the limb, design section 4 --------------------------------------------------------------


@dataclass(frozen=True)
class LimbNow:
    """The limb in one iteration."""

    recovery: float | None
    rom: float
    effort: float
    spasm: bool


def limb_now(cfg: Config, k: int) -> LimbNow:
    """rom, effort and spasm of iteration k; r linear from recovery to recovery_end."""
    p, n = cfg.limb, cfg.session.iterations
    r = p.recovery
    if r is not None and p.recovery_end is not None and n > 1:
        r = r + (p.recovery_end - r) * (k - 1) / (n - 1)
    rom, effort = (p.rom, p.effort) if r is None else (0.4 + 0.6 * r, r)
    spasm = p.spasm_iteration == k and p.spasm_duration > 0 and p.spasm_gain != 1.0
    return LimbNow(r, rom, effort, spasm)


def spasm_weight(t: float, start: float, duration: float) -> float:
    """The raised cosine 0 → 1 → 0 over [start, start + duration]."""
    if duration <= 0 or not start <= t <= start + duration:
        return 0.0
    return 0.5 - 0.5 * math.cos(TWO_PI * (t - start) / duration)


def limb_torque(cfg: Config, now: LimbNow, t: float, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    """F = K_eff (q_h − q) + B (q̇_h − q̇) + e F_0d, q_h = q_c + rom (q_d − q_c)."""
    p = cfg.limb
    stiffness = p.stiffness
    if now.spasm:
        w = spasm_weight(t, p.spasm_start, p.spasm_duration)
        stiffness = stiffness * (1.0 + (p.spasm_gain - 1.0) * w)
    qd, qd_dot, _ = desired(t)
    f0, _ = target(cfg, t, cfg.exercise.amplitude)
    qc = np.array([p.rest1, p.rest2])
    qh = qc + now.rom * (qd - qc)
    return stiffness * (qh - q) + p.damping * (now.rom * qd_dot - qdot) + now.effort * f0


# -- the plant, eq. 4 and design section 8 ---------------------------------------------------


def acceleration(cfg: Config, now: LimbNow, t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """q̈ from M q̈ + C q̇ + G = u + F, for x = [q1, q̇1, q2, q̇2]."""
    q, v = x[[0, 2]], x[[1, 3]]
    rhs = u + limb_torque(cfg, now, t, q, v) - coriolis_matrix(cfg, q, v) @ v
    return np.linalg.solve(mass_matrix(cfg, q), rhs - gravity_vector(cfg, q))


def step(cfg: Config, now: LimbNow, t: float, x: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """x after h with u held: classic RK4 or semi-implicit Euler."""

    def f(tt: float, xx: np.ndarray) -> np.ndarray:
        a = acceleration(cfg, now, tt, xx, u)
        return np.array([xx[1], a[0], xx[3], a[1]])

    if cfg.session.integrator == "semi-implicit-euler":
        a = acceleration(cfg, now, t, x, u)
        v = x[[1, 3]] + h * a
        return np.array([x[0] + h * v[0], v[0], x[2] + h * v[1], v[1]])
    k1 = f(t, x)
    k2 = f(t + h / 2, x + h / 2 * k1)
    k3 = f(t + h / 2, x + h / 2 * k2)
    k4 = f(t + h, x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


# -- fuzzy adaptation, design section 9 ------------------------------------------------------


@functools.lru_cache(maxsize=8)
def _fuzzy_system(rules: tuple[str, ...], terms: tuple[tuple[float, ...], ...]) -> Any:
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    inp, outp = np.arange(-1000, 1001) / 1000.0, 0.5 * (np.arange(-500, 501) / 500.0)
    x_t, x_f = ctrl.Antecedent(inp, "x_t"), ctrl.Antecedent(inp, "x_f")
    d_eps = ctrl.Consequent(outp, "d_eps", defuzzify_method="centroid")
    tc, ts, fc, fs, oc, os_ = terms
    for i, label in enumerate(LABELS):
        x_t[label] = fuzz.gaussmf(inp, tc[i], ts[i])
        x_f[label] = fuzz.gaussmf(inp, fc[i], fs[i])
        d_eps[label] = fuzz.gaussmf(outp, oc[i], os_[i])
    return ctrl.ControlSystem(
        [
            ctrl.Rule(x_t[row] & x_f[col], d_eps[rules[5 * i + j]])
            for i, row in enumerate(LABELS)
            for j, col in enumerate(LABELS)
        ]
    )


def fuzzy_delta(cfg: Config, x_t: float, x_f: float) -> float:
    """Δε of the rules (Mamdani min/min/max, centroid) through ``skfuzzy.control``."""
    from skfuzzy import control as ctrl

    p = cfg.fuzzy
    terms = (p.ttr_centres, p.ttr_sigmas, p.force_centres, p.force_sigmas, p.output_centres,
             p.output_sigmas)  # fmt: skip
    sim = ctrl.ControlSystemSimulation(_fuzzy_system(tuple(p.rules), terms), cache=False)
    sim.input["x_t"], sim.input["x_f"] = x_t, x_f
    sim.compute()
    return float(sim.output["d_eps"])


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


# -- a session -------------------------------------------------------------------------------


@dataclass
class OracleIteration:
    """What the oracle records of one iteration of one controller."""

    k: int
    amplitude: float
    """A_k, the target amplitude of this iteration [N·m]."""
    traces: dict[str, np.ndarray]
    """q, qdot, F, Fkd, tau, w, wdot, saturated ``(n, 2)`` and sigma ``(n,)`` per sample."""
    energy: float
    """E_k = Σ ½ (wᵀ K_P w + ẇᵀ M ẇ) Δt."""
    epsilon: float
    """The change of the target applied after this iteration."""
    diverged: bool


def oracle_session(cfg: Config, controller: str) -> list[OracleIteration]:
    """Every iteration of ``controller`` (``ilic`` or ``impedance``) in ``cfg``'s session."""
    c, s, sense = cfg.controller, cfg.session, cfg.sensing
    dt, n_iter = s.dt, s.iterations
    n = round(1.0 / dt)
    rng = np.random.default_rng(s.seed)
    draws = rng.uniform(-1.0, 1.0, size=(n_iter, n))
    std = sense.encoder_noise
    noise = rng.normal(0.0, std, size=(n_iter, n, 2)) if std > 0 else None
    rung = LAWS.index(c.law)
    a_x, b_xdd = (c.md, c.kd) if c.order == "printed" else (c.kd, c.md)
    lam = c.lam if rung >= 2 else 0.0
    sigma_max = c.sigma_max if rung >= 1 else math.inf
    limit = math.inf if cfg.robot.torque_max is None else cfg.robot.torque_max
    alpha = 1.0 - math.exp(-dt / sense.filter_tau)
    sigma_mem, ff_mem = np.zeros(n), np.zeros((n, 2))
    learn, history = True, []
    nominal = cfg.exercise.amplitude
    amplitude, nxt, previous = nominal, nominal, None
    adapt = controller == "ilic" and cfg.fuzzy.enabled
    out = []
    for k in range(1, n_iter + 1):
        now = limb_now(cfg, k)
        x = np.array(cfg.exercise.initial_state, dtype=float)
        rec = {key: np.zeros((n, 2)) for key in ("q", "qdot", "F", "Fkd", "tau", "w", "wdot")}
        rec["saturated"] = np.zeros((n, 2))
        rec["sigma"] = np.zeros(n)
        new_sigma, new_ff = sigma_mem.copy(), ff_mem.copy()
        f_filt = np.zeros(2)
        v_meas, q_last = x[[1, 3]].copy(), np.zeros(2)
        energy, diverged, done = 0.0, False, n
        for i in range(n):
            t = i * dt
            q, qdot = x[[0, 2]], x[[1, 3]]
            f = limb_torque(cfg, now, t, q, qdot)
            fkd, fkd_dot = target(cfg, t, amplitude)
            if i == 0:  # design section 5: the force filter starts on the target's slope
                f_filt = f - (sense.filter_tau * fkd_dot if sense.filter_start == "slope" else 0.0)
            f_dot = (f - f_filt) / sense.filter_tau
            f_filt = f_filt + alpha * (f - f_filt)
            if noise is not None:  # measured q with noise, q̇ from filtered differences
                qm = q + noise[k - 1, i]
                if i > 0:
                    v_meas = v_meas + alpha * ((qm - q_last) / dt - v_meas)
                q_last = qm
                qm_dot = v_meas.copy()
            else:
                qm, qm_dot = q, qdot
            qd, qd_dot, qd_ddot = desired(t)
            err, err_dot, fe = qd - qm, qd_dot - qm_dot, fkd - f
            w = a_x * err + c.cd * err_dot - fe  # eq. 14
            w_dot = a_x * err_dot - (fkd_dot - f_dot)  # eq. 15
            m, cm = mass_matrix(cfg, qm), coriolis_matrix(cfg, qm, qm_dot)
            sigma, sat = 0.0, np.zeros(2, dtype=bool)
            if controller == "ilic":
                sv = w_dot + lam * w
                phi = np.clip(sv / c.delta, -1.0, 1.0) if rung >= 1 else np.sign(sv)
                ff = ff_mem[i] if rung >= 3 else np.zeros(2)
                sigma = (
                    min(sigma_mem[i] + c.rho * float(sv @ phi), sigma_max)
                    if learn
                    else (sigma_mem[i])
                )
                tau = m @ (c.kp * w + cm @ w_dot + sigma * phi + ff)  # eq. 5
                sat = np.abs(tau) > limit
                if learn and sat.any():  # conditional integration: saturated joints hold
                    sigma = min(sigma_mem[i] + c.rho * float(sv[~sat] @ phi[~sat]), sigma_max)
                    tau = m @ (c.kp * w + cm @ w_dot + sigma * phi + ff)
                new_sigma[i] = sigma
                if rung >= 3 and learn:
                    grown = np.clip(ff_mem[i] + c.rho_ff * sv, -c.ff_max, c.ff_max)
                    new_ff[i] = np.where(sat, ff_mem[i], grown)
            else:  # eq. 1 in full
                x_cmd = (fe - a_x * err - c.cd * err_dot) / b_xdd
                tau = m @ (qd_ddot - x_cmd) + cm @ qm_dot + gravity_vector(cfg, qm) - f
                sat = np.abs(tau) > limit
            tau = np.clip(tau, -limit, limit)
            for key, val in (("q", q), ("qdot", qdot), ("F", f), ("tau", tau), ("w", w),
                             ("wdot", w_dot), ("saturated", sat)):  # fmt: skip
                rec[key][i] = val
            rec["Fkd"][i], rec["sigma"][i] = fkd, sigma
            energy += 0.5 * dt * (c.kp * float(w @ w) + float(w_dot @ m @ w_dot))
            if not np.all(np.isfinite(tau)):
                diverged, done = True, i
                break
            u = tau + cfg.disturbance.amplitude * draws[k - 1, i] * np.array(
                [math.sin(t), math.cos(t)]
            )
            h = dt / s.substeps
            for j in range(s.substeps):
                x = step(cfg, now, t + j * h, x, u, h)
            if not (np.all(np.abs(x[[0, 2]]) <= 1e3) and np.all(np.abs(x[[1, 3]]) <= 1e5)):
                diverged, done = True, i + 1
                break
        rec = {key: val[:done] for key, val in rec.items()}
        epsilon = 0.0
        if not diverged and adapt:  # design section 9
            qd_dot_all = np.array([desired(i * dt)[1] for i in range(n)])
            path = np.linalg.norm(rec["qdot"], axis=1).sum()
            ttr = path / np.linalg.norm(qd_dot_all, axis=1).sum()
            mean_f = float(np.mean(np.abs(rec["F"])))
            current = mean_f / amplitude if cfg.fuzzy.force_normalised else mean_f
            delta = 0.0
            if previous is not None:
                d_ttr = ttr - previous[0]
                d_f = (current - previous[1]) / previous[1] if previous[1] > 1e-12 else 0.0
                x_t = _clip(d_ttr / cfg.fuzzy.ttr_scale, -1.0, 1.0)
                x_f = _clip(d_f / cfg.fuzzy.force_scale, -1.0, 1.0)
                delta = fuzzy_delta(cfg, x_t, x_f)
            previous = (ttr, current)
            lo, hi = cfg.fuzzy.min_scale * nominal, cfg.fuzzy.max_scale * nominal
            nxt = _clip((1.0 + _clip(delta, -0.5, 0.5)) * amplitude, lo, hi)
            epsilon = nxt / amplitude - 1.0
        out.append(OracleIteration(k, amplitude, rec, energy, epsilon, diverged))
        if diverged:
            break
        if adapt:
            amplitude = nxt
        if controller == "ilic":
            if learn:
                sigma_mem, ff_mem = new_sigma, new_ff
            history.append(math.sqrt(float(np.mean((rec["Fkd"] - rec["F"]) ** 2))))
            tol = c.stop_tol
            if tol > 0 and learn:  # paper section 4: the learning stop
                grew = len(history) >= 3 and history[-1] > history[-2] > history[-3]
                learn = not (history[-1] < tol or grew)
    return out


def plain_session(cfg: Config, controller: str) -> list[dict[str, np.ndarray]]:
    """The traces of :func:`oracle_session`, one dict per iteration (the benchmark's baseline)."""
    return [it.traces for it in oracle_session(cfg, controller)]
