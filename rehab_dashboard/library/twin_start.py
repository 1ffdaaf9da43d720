"""A start for a twin's least squares, from the limb model's linear parts.

For a given rom, F is linear in K, B and e, and in K·q_c (or q_c, K fixed): a bounded linear
least squares gives them. rom itself comes from one linear least squares in which K·rom and B·rom
are free of K and B. The columns come from the core's limb function
(:func:`~rehab_dashboard.library.twin_model.model_torque`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.optimize import lsq_linear

from rehab_dashboard.library.twin_model import RepData, bounds, model_torque

__all__ = ["initial_guess"]


def _set(x: np.ndarray, keys: list[str], **values: float) -> np.ndarray:
    y = x.copy()
    for k, v in values.items():
        if k in keys:
            y[keys.index(k)] = v
    return y


def _rom_candidates(
    reps: Sequence[RepData], keys: list[str], base: np.ndarray, weights: np.ndarray
) -> list[float]:
    """rom from one linear least squares in which K·rom and B·rom are free of K and B.

    With rom = 0 and rom = 1 the model gives the columns of K (q_c − q) and of K (q_d − q_c),
    and the same for B; their coefficients' ratio is rom (a stiffness or damping that is not
    fitted gives rom directly).
    """
    lin = [k for k in ("stiffness", "damping", "effort") if k in keys]
    zero = _set(base, keys, rom=0.0, **{k: 0.0 for k in lin})
    cols: list[list[np.ndarray]] = []
    for k in ("stiffness", "damping"):
        fixed = k not in keys
        on = _set(zero, keys, **({} if fixed else {k: 1.0}))
        if fixed and getattr(reps[0].limb, k) == 0.0:
            continue
        if not fixed:
            cols.append([model_torque(r, keys, on) - model_torque(r, keys, zero) for r in reps])
        one = _set(on, keys, rom=1.0)
        cols.append([model_torque(r, keys, one) - model_torque(r, keys, on) for r in reps])
    if "effort" in keys:
        e = _set(zero, keys, effort=1.0)
        cols.append([model_torque(r, keys, e) - model_torque(r, keys, zero) for r in reps])
    if not cols:
        return []
    a = np.stack([np.concatenate([(c * weights).ravel() for c in col]) for col in cols], axis=1)
    offset = [model_torque(r, keys, zero) for r in reps]
    rhs = np.concatenate([((r.F - f) * weights).ravel() for r, f in zip(reps, offset, strict=True)])
    coef = np.linalg.lstsq(a, rhs, rcond=None)[0]
    out = []
    i = 0
    for k in ("stiffness", "damping"):
        if k not in keys and getattr(reps[0].limb, k) == 0.0:
            continue
        if k in keys:
            if abs(coef[i]) > 1e-12:
                out.append(float(coef[i + 1] / coef[i]))
            i += 2
        else:
            out.append(float(coef[i]))
            i += 1
    return out


def initial_guess(
    reps: Sequence[RepData], keys: Sequence[str], base: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    """A start for the least squares of ``keys`` from ``reps``, from the model's linear parts,
    each joint's residual scaled by ``weights`` ``(2,)`` (1/σ_j [1/(N·m)], or ones).

    For a given rom, F is linear in K, B and e, and in K·q_c (or q_c, K fixed): a bounded linear
    least squares gives them. rom itself is tried at its value in ``base`` and at the values a
    linear least squares in K, K·rom, B, B·rom and e suggests (:func:`_rom_candidates`); the
    best start within the config's ranges wins. The columns come from the core's limb function.
    """
    keys = list(keys)
    lin = [k for k in keys if k in ("stiffness", "damping", "effort")]
    rests = [k for k in keys if k in ("rest1", "rest2")]
    lo_rom, hi_rom, _ = bounds("rom")
    roms: list[float | None] = [None]
    if "rom" in keys:
        roms = [float(base[keys.index("rom")])]
        roms += [min(hi_rom, max(lo_rom, r)) for r in _rom_candidates(reps, keys, base, weights)]
    best, best_cost = base.copy(), math.inf
    for rom in roms:
        x = base.copy() if rom is None else _set(base, keys, rom=rom)
        x = _set(x, keys, **{k: 0.0 for k in lin + rests})
        rows, rhs = [], []
        for r in reps:
            zero = model_torque(r, keys, x)
            mine = []
            for k in lin:
                mine.append(model_torque(r, keys, _set(x, keys, **{k: 1.0})) - zero)
            for k in rests:  # the coefficient is K·q_c when K is fitted, else q_c
                off = _set(x, keys, stiffness=1.0)
                on = _set(off, keys, **{k: 1.0})
                mine.append(model_torque(r, keys, on) - model_torque(r, keys, off))
            if mine:
                rows.append((np.stack(mine, axis=-1) * weights[:, None]).reshape(-1, len(mine)))
            rhs.append(((r.F - zero) * weights).ravel())
        b = np.concatenate(rhs)
        coef = np.zeros(0)
        if rows:
            a = np.concatenate(rows)
            lo = [bounds(k)[0] for k in lin] + [-np.inf] * len(rests)
            hi = [bounds(k)[1] for k in lin] + [np.inf] * len(rests)
            coef = lsq_linear(a, b, bounds=(lo, hi)).x
            b = a @ coef - b
        cost = float(np.sum(b**2))
        if cost < best_cost:
            best_cost = cost
            best = _set(x, keys, **dict(zip(lin + rests, map(float, coef), strict=True)))
            stiff = best[keys.index("stiffness")] if "stiffness" in keys else 1.0
            for k in rests:
                best[keys.index(k)] = best[keys.index(k)] / stiff if abs(stiff) > 1e-9 else 0.0
    lo_all = np.array([bounds(k)[0] for k in keys])
    hi_all = np.array([bounds(k)[1] for k in keys])
    return np.clip(best, lo_all, hi_all)
