"""What a person reads for every config key: a short label and a help text in plain words.

The one source of the words for a key: the dashboard's field labels and hover help, the status
line, ``--show-config`` and ``docs/parameters.md`` all read :data:`KEY_TEXTS` (through
:func:`~rehab_dashboard.core.config.param_table`, which joins it to each field's unit and range).
A help text says what the key means and what raising it does; :func:`help_text` adds its unit,
its allowed range and its key. Design section 12 names the keys.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["KEY_TEXTS", "KeyText", "field_label", "help_text", "key_label"]


@dataclass(frozen=True)
class KeyText:
    """The words of one key."""

    label: str
    """What a field of the key is called (without its unit)."""
    help: str
    """Its meaning and what raising it does, in plain words."""


def _t(label: str, help: str) -> KeyText:
    return KeyText(label, help)


_TEXTS = {
    # -- robot (paper section 3, eq. 4) ------------------------------------------------------
    "robot.m1": _t("Link 1 mass m1", "Mass of the robot's upper-arm link (shoulder to elbow). "
                   "A heavier link needs more motor torque to move and to hold up."),
    "robot.m2": _t("Link 2 mass m2", "Mass of the robot's forearm link (elbow to hand). A "
                   "heavier link needs more motor torque to move and to hold up."),
    "robot.l1": _t("Link 1 length l1", "Length of the upper-arm link, shoulder to elbow. A longer "
                   "link carries the hand further and needs more torque."),
    "robot.l2": _t("Link 2 length l2", "Length of the forearm link, elbow to hand. A longer link "
                   "carries the hand further and needs more torque."),
    "robot.lc1": _t("Link 1 centre of mass lc1", "Distance from the shoulder to the upper-arm "
                    "link's centre of mass. Further out, gravity pulls harder on the shoulder."),
    "robot.lc2": _t("Link 2 centre of mass lc2", "Distance from the elbow to the forearm link's "
                    "centre of mass. Further out, gravity pulls harder on the elbow."),
    "robot.I1": _t("Link 1 inertia I1", "How hard the upper-arm link is to turn, about its centre "
                   "of mass. Raising it needs more torque to speed the link up or slow it down."),
    "robot.I2": _t("Link 2 inertia I2", "How hard the forearm link is to turn, about its centre "
                   "of mass. Raising it needs more torque to speed the link up or slow it down."),
    "robot.g": _t("Gravity g", "Gravity: 9.81 on Earth. The arm feels g·cos(tilt) in the plane "
                  "it moves in (all of it in a vertical plane, none in a horizontal one). Raising "
                  "it makes the motors hold up more."),
    "robot.gravity_tilt": _t("Plane tilt β", "How far the plane the arm moves in leans from "
                             "vertical: 0 for an arm moving up and down, π/2 (1.5708) for one "
                             "moving on a table, with no gravity to hold up. Read from a robot "
                             "file's mounting."),
    "robot.torque_max": _t("Actuator limit τ_max", "The most torque each motor can give: the "
                           "command is cut off there, and learning pauses while it is. Empty: "
                           "no limit. Lowering it spares the patient strong pushes but can slow "
                           "or stop the tracking."),
    "robot.urdf": _t("Robot file (URDF)", "The robot description file the values above were "
                     "read from: a record of where they came from."),
    "robot.xacro_args": _t("xacro arguments", "The arguments a xacro robot file is expanded "
                           "with, as NAME:=VALUE pairs separated by spaces (as xacro takes them)."),
    "robot.joint_offsets": _t("Joint offsets φ", "The angle of each link from the horizontal "
                              "(joint 1) or from link 1 (joint 2) when the robot file's joint "
                              "reads 0: the model's angle is s·(the file's angle) + φ. Read "
                              "from the file; the 3D view draws the file's robot through it."),
    "robot.joint_signs": _t("Joint senses s", "+1 where the robot file's joint axis turns the "
                            "way the model's angle grows, −1 where it turns the other way. "
                            "Read from the file."),
    "fuzzy.system": _t("Fuzzy system", "A fuzzy system of any shape read from a .fis file "
                       "(Mamdani or Sugeno, its own terms, ranges and rules), in place of the "
                       "5×5 table and terms above; empty: those."),
    # -- limb (design section 4) -------------------------------------------------------------
    "limb.stiffness": _t("Limb stiffness K", "How stiff the patient's joints are: the torque the "
                         "limb pushes back with per radian it is moved off its own path. Raising "
                         "it models a stiffer, more spastic arm: more torque for the same motion."),
    "limb.damping": _t("Limb damping B", "How much the patient's limb resists speed. Raising it "
                       "makes quick movement harder and the interaction torque larger."),
    "limb.rom": _t("Range of motion", "The share of the exercise's movement the patient's own arm "
                   "reaches (1: all of it). Lowering it models a patient who falls short, whom "
                   "the robot must carry further."),
    "limb.effort": _t("Voluntary effort", "The patient's own push, as a share of the target "
                      "torque (1: all of it). Lowering it models a weaker patient; the robot "
                      "then supplies more."),
    "limb.recovery": _t("Recovery level r", "How recovered the patient is, from 0 (not at all) to "
                        "1 (fully). When set, it decides the range of motion (0.4 + 0.6 r) and "
                        "the effort (r): raising it models a stronger patient. Empty: set those "
                        "two directly."),
    "limb.recovery_end": _t("Recovery at last iteration", "The recovery level at the last "
                            "iteration: r moves in even steps from the recovery level to this "
                            "one, a patient improving during the session. Empty: r stays put."),
    "limb.rest1": _t("Rest posture, shoulder", "Where the patient's shoulder stays when they do "
                     "not move with the exercise (q_c): the limb moves from here towards the "
                     "desired path by its range of motion. Usually fitted from a recording."),
    "limb.rest2": _t("Rest posture, elbow", "Where the patient's elbow stays when they do not "
                     "move with the exercise (q_c), like the shoulder's. Usually fitted from a "
                     "recording."),
    "limb.spasm_iteration": _t("Spasm in iteration (0: none)", "The repetition in which the "
                               "patient's limb has a spasm, a sudden stiffening. 0: no spasm."),
    "limb.spasm_start": _t("Spasm start", "When the spasm begins within the 1 s repetition."),
    "limb.spasm_duration": _t("Spasm duration", "How long the spasm lasts; it must end within the "
                              "1 s repetition. Raising it makes a longer spasm."),
    "limb.spasm_gain": _t("Spasm gain (× K)", "How many times stiffer the limb is at the height of "
                          "the spasm. Raising it makes the spasm stronger."),
    # -- exercise (design section 3) ---------------------------------------------------------
    "exercise.target": _t("Target profile", "The interaction torque the therapist asks for over "
                          "each repetition: constant, or rising and falling as a sine wave."),
    "exercise.amplitude": _t("Target amplitude", "How hard patient and robot should press on each "
                             "other: the target interaction torque (its peak, for a sine). "
                             "Raising it asks for a firmer push."),
    "exercise.initial_state": _t("Start state S(0)", "Joint angles and speeds [q1, q̇1, q2, q̇2] at "
                                 "the start of every repetition. A start off the exercise's own "
                                 "speed leaves an error at t = 0 that no learning removes."),
    # -- controller (paper eqs. 1, 3, 5–6; design section 7) ---------------------------------
    "controller.law": _t("ILIC law", "Which version of the learning controller runs: printed "
                         "(the paper's equations as printed; they do not settle down), then "
                         "boundary-layer, sliding and recommended, each adding a repair (R1–R4)."),
    "controller.kp": _t("K_P", "How hard the learning controller pulls the error back to zero "
                        "(K_P = kp·I, eq. 5). Raising it tracks more tightly but asks for more, "
                        "and more jittery, motor torque."),
    "controller.rho": _t("ρ (learning gain)", "How fast the controller learns its correction σ̂ "
                         "from one repetition to the next (eq. 6). Raising it learns faster but "
                         "overreacts more to noise."),
    "controller.md": _t("M_d", "Weight of the position error X in the controller's error "
                        "measure (eq. 3, printed order). Raising it makes position count more "
                        "against force."),
    "controller.cd": _t("C_d", "Weight of the speed error Ẋ in the controller's error measure "
                        "(eq. 3). Raising it damps the motion more."),
    "controller.kd": _t("K_d", "Weight of the acceleration error Ẍ in the target behaviour "
                        "(eq. 1); above 0. Used by traditional control: raising it makes that "
                        "controller react more slowly."),
    "controller.order": _t("Impedance order", "Which weight goes with which error: printed (as "
                           "in the paper: M_d on X, K_d on Ẍ) or textbook (M_d on Ẍ, K_d on X). "
                           "ILIC's result is the same either way."),
    "controller.delta": _t("δ boundary layer (R1)", "Width of the zone in which the switching "
                           "term eases in, φ(s) = sat(s/δ) (repair R1). Raising it smooths the "
                           "motor torque (less chatter) but tracks a little less tightly. Its "
                           "unit mixes rad, rad/s and N·m, as eq. 3 adds them."),
    "controller.sigma_max": _t("σ_max projection (R2)", "Ceiling of the learned correction σ̂ "
                               "(repair R2). Without it σ̂ only grows, as in the law as printed; "
                               "lowering it caps the correction and the torque it asks for."),
    "controller.lam": _t("λ sliding (R3)", "How much the error itself, not only its rate, drives "
                         "the learning: s = ẇ + λw (repair R3). Raising it pulls the error to "
                         "zero faster; 0 is the paper's s = ẇ, with which the error never "
                         "shrinks."),
    "controller.rho_ff": _t("ρ_ff feedforward (R4)", "How fast the learned feedforward ς̂ (repair "
                            "R4) takes up the part of the error that repeats every repetition. "
                            "Raising it learns the exercise faster; too high, it overshoots."),
    "controller.ff_max": _t("ς_max feedforward bound (R4)", "Ceiling of the learned feedforward "
                            "ς̂. Raising it lets the controller learn larger repeating "
                            "corrections, and ask for larger motor torques."),
    "controller.stop_tol": _t("Learning stop", "Freeze the learning once an iteration's torque "
                              "error (RMS) is below this, or the error grew twice in a row; 0: "
                              "never. Raising it stops earlier, before sensor noise builds up."),
    # -- fuzzy (paper section 2.1; design section 9) -----------------------------------------
    "fuzzy.enabled": _t("Fuzzy adaptation", "Let the fuzzy rules raise or lower the target torque "
                        "between iterations, from how the patient's movement (TTR) and force (F̄) "
                        "changed."),
    "fuzzy.rules": _t("Fuzzy rules", "The 5×5 rule table: for each change of movement (ΔTTR, "
                      "rows) and of force (ΔF̄, columns), from NB (negative big) through NS, ZE "
                      "(zero), PS to PB (positive big), the change of the target (Δε)."),
    "fuzzy.force_normalised": _t("Force relative to target", "Judge the change of force from F̄ "
                                 "divided by the target amplitude, so the rules do not react to "
                                 "their own last change of target (off: the paper's raw F̄)."),
    "fuzzy.ttr_scale": _t("ΔTTR scale", "The change of TTR the rules count as fully big "
                          "(x_T = 1). Raising it makes them react less to changes of movement."),
    "fuzzy.force_scale": _t("ΔF̄ scale", "The relative change of F̄ the rules count as fully big "
                            "(x_F = 1). Raising it makes them react less to changes of force."),
    "fuzzy.min_scale": _t("Lowest target", "The target amplitude never falls below this share "
                          "of the nominal one."),
    "fuzzy.max_scale": _t("Highest target", "The target amplitude never rises above this multiple "
                          "of the nominal one."),
    "fuzzy.ttr_centres": _t("ΔTTR term centres", "Where the five terms NB … PB of the movement "
                            "change sit, on −1 to 1."),
    "fuzzy.ttr_sigmas": _t("ΔTTR term widths", "How wide each of the five movement terms is (a "
                           "bell's σ). Wider terms overlap more and blend neighbouring rules."),
    "fuzzy.force_centres": _t("ΔF̄ term centres", "Where the five terms NB … PB of the force "
                              "change sit, on −1 to 1."),
    "fuzzy.force_sigmas": _t("ΔF̄ term widths", "How wide each of the five force terms is (a "
                             "bell's σ). Wider terms overlap more and blend neighbouring rules."),
    "fuzzy.output_centres": _t("Δε term centres", "Where the five terms NB … PB of the target "
                               "change sit, on −0.5 to 0.5."),
    "fuzzy.output_sigmas": _t("Δε term widths", "How wide each of the five target-change terms is "
                              "(a bell's σ). Wider terms give smoother changes of target."),
    "fuzzy.fis": _t("Fuzzy system file (.fis)", "The MATLAB .fis file the terms and rules were "
                    "read from: a record of where they came from."),
    # -- sensing (design section 5) ----------------------------------------------------------
    "sensing.filter_tau": _t("Force-rate filter τ_f", "Time constant of the filter that estimates "
                             "how fast the interaction torque changes (Ḟ). Raising it smooths "
                             "the estimate but delays it."),
    "sensing.encoder_noise": _t("Encoder noise", "Random error of the joint angle sensors (its "
                                "standard deviation). Raising it adds noise that the learning "
                                "can gather over the iterations."),
    "sensing.filter_start": _t("Force filter start", "How the force-rate filter starts each "
                               "repetition: slope (on the target's slope, no start-up error) or "
                               "measured (at the force measured, which repeats an error at "
                               "t = 0)."),
    # -- disturbance (paper section 3) -------------------------------------------------------
    "disturbance.amplitude": _t("Disturbance τ_d", "Size of the random torque that jolts the robot "
                                "at every 1 ms step (τ_d = d_m·[sin t, cos t], d_m drawn from "
                                "−1 to 1). 0: none. Raising it makes tracking harder."),
    # -- session (design section 8) ----------------------------------------------------------
    "session.iterations": _t("Iterations N", "How many repetitions of the 1 s exercise the session "
                             "runs; ILIC learns from each one for the next."),
    "session.seed": _t("Seed", "The number that fixes the random disturbance and noise: the same "
                       "seed gives the same session, bit for bit."),
    "session.dt": _t("Control period Δt", "Time between two updates of the controller (1 ms: a "
                     "thousand a second). Raising it makes control coarser, and can upset it."),
    "session.integrator": _t("Integrator", "How the simulation steps the arm's motion: rk4 "
                             "(accurate) or semi-implicit-euler (cheaper, less accurate)."),
    "session.substeps": _t("Integrator sub-steps", "Simulation steps per control period. Raising "
                           "it makes the simulation more accurate and slower."),
    "session.torque_limit": _t("Safety flag |τ|", "Motor torque above which a session is flagged "
                               "unsafe. It only reports, it limits nothing (robot.torque_max "
                               "does). Lowering it flags gentler sessions."),
}  # fmt: skip

KEY_TEXTS: dict[str, KeyText] = dict(_TEXTS)
"""The label and help text of every config key (``tests/test_config.py`` checks that every key
has one, and only those)."""

_NO_UNIT = ("", "1")


def key_label(key: str) -> str:
    """The label of ``key`` (the key itself when it has none); the keys of design section 12."""
    text = KEY_TEXTS.get(key)
    return text.label if text is not None else key


def field_label(key: str, unit: str) -> str:
    """The label of a field of ``key``: its label and, when it has one, its ``unit`` in brackets
    (``K_P [1/s²]``); a unit that is only a note (``mixed (eq. 3)``) is left to the help."""
    label = key_label(key)
    if unit in _NO_UNIT or unit.startswith("mixed") or "," in unit:
        return label
    return f"{label} [{unit}]"


def help_text(key: str, unit: str, allowed: str) -> str:
    """The help of ``key`` as the dashboard shows it on hover: the words, the ``unit``, the
    ``allowed`` values and the key (``limb.stiffness``, as ``--set`` and the files name it: design
    section 12)."""
    text = KEY_TEXTS.get(key)
    words = text.help if text is not None else ""
    unit_part = f"Unit: {unit}. " if unit not in _NO_UNIT else ""
    return f"{words} {unit_part}Allowed: {allowed}. Key: {key}.".strip()
