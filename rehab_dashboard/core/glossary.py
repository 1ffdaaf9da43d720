"""What every measure and every symbol on screen means, in plain words: the one source of the
dashboard's hover help on the summary card, its *How to read this* panel and the measures'
section of ``docs/parameters.md``.

:data:`MEASURE_HELP` covers every measure of an iteration (:data:`~rehab_dashboard.core.results.
METRIC_KEYS`, design section 10): what it is and which way is better. :data:`TERMS` covers the
symbols the screen uses without a key of their own (the rule table's labels, TTR, F̄, E_k, the
unit "mixed"). The config keys' words are in :mod:`rehab_dashboard.core.config.texts`.
"""

from __future__ import annotations

__all__ = ["MEASURE_HELP", "TERMS"]

MEASURE_HELP: dict[str, str] = {
    "k": "The iteration: one 1 s repetition of the exercise, counted from 1.",
    "force_rms": "Torque error RMS: how far the interaction torque F is from its target F_kd, on "
    "average over the repetition (root mean square, both joints). Lower is better.",
    "force_max": "Torque error max: the largest gap between F and its target in the repetition. "
    "Lower is better.",
    "force_band": "Torque error band: the largest gap between F and its target after the first "
    "0.1 s (the start-up left out); the paper's figures draw it as ±band. Lower is better.",
    "position_rms": "Position error RMS: how far the joints are from the exercise's path, on "
    "average (rad; × 57.3 for degrees). Lower is better.",
    "speed_rms": "Speed error RMS: how far the joint speeds are from the exercise's. Lower is "
    "better.",
    "ttr": "Tracking ratio TTR: the path the joints moved over the path the exercise asks for. 1: "
    "the whole movement; below 1, the arm fell short; above 1, it moved further.",
    "mean_force": "F̄: the mean size |F| of the interaction torque over the repetition. A sine "
    "target followed exactly gives 0.64 × its amplitude (the mean of |sin| is 2/π).",
    "epsilon": "ε: the change of target the fuzzy rules applied after this iteration, as a share "
    "(+0.1: 10 % more). 0 without adaptation.",
    "target_amplitude": "A_k: the target amplitude of this iteration, after the fuzzy changes.",
    "energy": "E_k: the controller's error energy over the repetition, ∫ ½(wᵀK_P w + ẇᵀMẇ) dt "
    "(eqs. 7–8). The paper's theorem says it does not grow from one iteration to the next. Its "
    "unit is mixed: eq. 3 adds rad, rad/s and N·m.",
    "peak_torque": "Peak |τ|: the largest motor torque in the repetition, either joint; compare "
    "with the safety flag and the actuator limit. Lower is gentler.",
    "torque_rms": "τ RMS: the motor torque's typical size over the repetition.",
    "chatter": "τ chatter: how much the motor torque jumps from one 1 ms step to the next, on "
    "average. Lower is smoother for the patient and the motor.",
    "saturation": "At actuator limit: the share of samples at which a motor gave its most "
    "torque (robot.torque_max) and could not give what the controller asked.",
    "settling_time": "Settling time: when the torque last entered ±5 % of a constant target and "
    "stayed. Lower is better; none: it never settled.",
    "overshoot_pct": "Overshoot: how far past the constant target the torque went after first "
    "reaching ±5 % of it, in % of the target. Lower is better.",
    "sparc": "SPARC: smoothness of the hand's speed (spectral arc length). Closer to 0 is "
    "smoother.",
    "ldlj": "LDLJ: smoothness of the hand's motion from its jerk (log dimensionless jerk). "
    "Higher (closer to 0) is smoother.",
    "path_length_ratio": "Hand path ratio: the length of the hand's path over the desired one. "
    "1: as long as asked; above 1, the hand wandered.",
}
"""The help text of every per-iteration measure."""

TERMS: dict[str, str] = {
    "NB … PB": "The rule table's five labels, from negative big to positive big: NB, NS "
    "(negative small), ZE (zero), PS (positive small), PB. Rows: the change of movement "
    "(ΔTTR); columns: the change of force (ΔF̄); a cell: the change of target (Δε) it asks for.",
    "ΔTTR, ΔF̄": "How the movement (TTR) and the mean force (F̄) changed from the iteration "
    "before; the fuzzy rules read them scaled to −1 … 1 (x_T, x_F).",
    "Δε, ε": "The change of target the rules ask for (Δε), and the one applied (ε, within "
    "±0.5 and the target's limits).",
    "F, F_kd": "The interaction torque between patient and robot at a joint (F, N·m), and the "
    "target it should follow (F_kd).",
    "τ": "The robot's motor torque at a joint (N·m).",
    "q, q_d": "The joint angles (rad, from the horizontal) and the exercise's path q_d.",
    "w, s": "The controller's error measure w = M_d·X + C_d·Ẋ − F_e (eq. 3) and its switching "
    "variable s (eqs. 5–6).",
    "mixed": "The unit of E_k, δ and σ_max: eq. 3 adds an angle (rad), a speed (rad/s) and a "
    "torque (N·m), so their sum has no single unit.",
}
"""The help text of the symbols the screen uses beyond the keys and the measures."""
