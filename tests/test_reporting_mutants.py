"""What a person reads from the figures and the paper's reproduction, checked against plotly's
own validation, the README, or a second computation: a general system's panels and ticks, the
design's terms drawn to their peaks, the surface's ring and margins, the iteration axis's steps,
the actuator-limit figure's iteration, E_k's early share, the start sentence and the force-band
tolerance at its boundary (each figure read as plotly draws it).
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import plotly.graph_objects as go
import pytest

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.dynamics import mass_matrix, robot_array
from rehab_dashboard.core.recovery import DEFAULT_RULES, fuzzy_terms
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.library import fis
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.reporting.figures import convergence, force_tracking_figure
from rehab_dashboard.reporting.figures.session import membership_figure, surface_figure
from rehab_dashboard.reporting.figures.system import system_membership_figure
from rehab_dashboard.reporting.report_paper import reproduction_html
from rehab_dashboard.reporting.reproduce import Reproduction, energy_share
from rehab_dashboard.reporting.reproduce.variable import band_quiet
from rehab_dashboard.reporting.reproduce.verdicts import (
    NOT_REPRODUCED,
    PAPER_BAND,
    REPRODUCED,
    start_sentence,
)

ROOT = Path(__file__).resolve().parents[1]
FIS = ROOT / "tests" / "data" / "fis" / "aircraft_landing_mamdani_4x5_prodimp.fis"


def _validated(fig: go.Figure) -> dict[str, Any]:
    """The figure's JSON, as plotly's validation accepts it (raises on a value it refuses)."""
    doc = json.loads(fig.to_json())
    go.Figure(doc)
    return doc


def _short(scenario: str, n: int = 2, **over: Any) -> SessionResult:
    return run_session(scenario_config(scenario).with_overrides({"session.iterations": n, **over}))


# -- a general system's membership panels ----------------------------------------------------------
def test_a_systems_panels_stack_without_overlap_and_every_reference_is_an_axis() -> None:
    system = fis.fis_system(FIS.read_bytes(), source=FIS.name)
    fig = system_membership_figure(system)
    layout = _validated(fig)["layout"]

    def axis(ref: str) -> str:  # "x2" -> "xaxis2", "y" -> "yaxis"
        return f"{ref[0]}axis{ref[1:]}"

    refs = [(t.xaxis, t.yaxis) for t in fig.data]
    refs += [(a["xref"], a["yref"]) for a in layout["annotations"]]
    assert all(axis(x) in layout and axis(y) in layout for x, y in refs), refs
    panels = [*system.inputs, system.output]
    domains = [layout[f"yaxis{'' if i == 1 else i}"]["domain"] for i in range(1, len(panels) + 1)]
    for (lo, hi), below in zip(domains, [*domains[1:], None], strict=True):
        assert 0 <= lo < hi <= 1
        if below is not None:  # input 1 on top, then input 2, then the output
            assert below[1] <= lo
    for i, var in enumerate(panels, start=1):
        y_axis = layout[f"yaxis{'' if i == 1 else i}"]
        mus = np.concatenate([np.asarray(t.y, float) for t in fig.data if t.yaxis == f"y{i}"
                              or (i == 1 and t.yaxis == "y")])  # fmt: skip
        assert len(mus) == len(var.terms) * len(fig.data[0].x)
        ticks = y_axis["tickvals"]  # the μ axis is labelled at the lowest and highest μ drawn
        assert min(ticks) == pytest.approx(mus.min()) and max(ticks) == pytest.approx(mus.max())


# -- the design's terms ----------------------------------------------------------------------------
def test_the_designs_terms_are_drawn_up_to_their_peak_at_their_centre() -> None:
    terms = fuzzy_terms(None)
    fig = membership_figure()
    _validated(fig)
    centres = {"x": terms.ttr_centres, "x2": terms.output_centres}
    for tr in fig.data:
        x, y = np.asarray(tr.x, float), np.asarray(tr.y, float)
        assert y.max() == pytest.approx(1.0, abs=1e-6), tr.name
        assert x[np.argmax(y)] == pytest.approx(
            centres[tr.xaxis][("NB", "NS", "ZE", "PS", "PB").index(tr.name)], abs=1e-6
        )


# -- the control surface ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def recovering() -> SessionResult:
    return _short("recovering-patient", 3)


def test_the_surface_rings_only_an_iteration_on_its_path(recovering: SessionResult) -> None:
    assert recovering.config.fuzzy.enabled
    path_ks = list(surface_figure(DEFAULT_RULES, recovering).data[1].customdata)
    assert path_ks == [m.k for m in recovering.ilic.metrics[1:]]
    for selected in (None, 1):  # nothing selected; the first iteration, before the path starts
        fig = surface_figure(DEFAULT_RULES, recovering, selected=selected)
        assert [t.name for t in fig.data] == ["Δε", "session path (k)"]
    fig = surface_figure(DEFAULT_RULES, recovering, selected=2)
    ring = fig.data[-1]
    m = recovering.ilic.metrics[1]
    assert ring.name == "iteration 2"
    assert (ring.x[0], ring.y[0]) == pytest.approx((np.clip(m.x_f, -1, 1), np.clip(m.x_t, -1, 1)))


def test_the_surface_leaves_the_same_share_of_each_range_as_margin() -> None:
    """The design's [-1, 1] and a system's own ranges (0–1000, ±30) get the same margin as a
    share of their span, small beside the span."""
    values = fis.read_fis(FIS)
    cfg = Config().with_overrides(values)
    system = fis.fis_system(FIS.read_bytes())
    shares = []
    for fig, (xr, yr) in (
        (surface_figure(DEFAULT_RULES), ((-1.0, 1.0), (-1.0, 1.0))),
        (surface_figure(DEFAULT_RULES, terms=cfg.fuzzy),
         (system.inputs[1].range, system.inputs[0].range)),
    ):  # fmt: skip
        for shown, (lo, hi) in ((fig.layout.xaxis.range, xr), (fig.layout.yaxis.range, yr)):
            left, right = lo - shown[0], shown[1] - hi
            assert left == pytest.approx(right)
            shares.append(left / (hi - lo))
    assert 0 < shares[0] < 0.1
    assert shares == pytest.approx([shares[0]] * len(shares))


# -- the iteration axis ----------------------------------------------------------------------------
def test_the_iteration_axis_steps_are_one_two_five_per_decade_up_to_the_longest_session() -> None:
    incrs = convergence._K_INCRS
    assert list(incrs) == sorted(set(incrs))
    for step in incrs:
        e = math.floor(math.log10(step))
        assert step / 10**e in (1, 2, 5), step
    decades = {math.floor(math.log10(s)) for s in incrs}
    assert decades == set(range(max(decades) + 1))  # no decade skipped
    longest = {f.name: f for f in dataclasses.fields(Config().session)}["iterations"]
    assert incrs[-1] * 10 >= longest.metadata["hi"]  # the longest session: at most ten labels


# -- the paper's report ----------------------------------------------------------------------------
def test_the_actuator_limit_figure_draws_the_iteration_its_title_names() -> None:
    c = _short("paper-constant-force", 3)
    v = _short("paper-variable-force", 2)
    lim = _short("paper-constant-force", 3, **{"robot.torque_max": 60.0})
    rep = Reproduction(c, v, v, v, v, lim, claims=())
    html = reproduction_html(rep)
    section = html.split("<h2>Constant force with the actuator limit", 1)[1].split("<h2>", 1)[0]
    last = lim.ilic.iterations[-1]
    assert f"iteration {last.k}" in section
    start = section.index("Plotly.newPlot(")
    args = section[start + len("Plotly.newPlot(") :]
    args = args[args.index(",") + 1 :].lstrip()
    drawn, _ = json.JSONDecoder().raw_decode(args)
    want = json.loads(force_tracking_figure(last.trace, "", "ilic").to_json())["data"]
    first = json.loads(force_tracking_figure(lim.ilic.iterations[0].trace, "", "ilic").to_json())[
        "data"
    ]
    assert drawn == want and drawn != first


# -- the reproduction's verdicts -------------------------------------------------------------------
def test_the_early_share_of_e_k_is_that_of_the_integrand_with_the_whole_mass_matrix() -> None:
    c = _short("paper-constant-force", 2)
    run = c.ilic
    tr = run.iterations[1].trace
    kp = c.config.controller.kp
    p = robot_array(c.config.robot)
    dens = np.array(
        [
            0.5 * (kp * w @ w + wd @ mass_matrix(q, p) @ wd)
            for w, wd, q in zip(tr.w, tr.wdot, tr.q, strict=True)
        ]
    )
    for until in (0.05, 0.1, 0.5):
        want = dens[tr.t < until].sum() / dens.sum()
        assert energy_share(c, run, 2, until) == pytest.approx(want, rel=1e-9)


def test_the_start_sentence_says_whether_the_start_is_on_the_desired_speed() -> None:
    off = _short("paper-constant-force", 1)
    tr = off.ilic.iterations[0].trace
    v, vd = tr.qdot[0, 0], tr.qd_dot[0, 0]
    assert abs(v - vd) > 1.0  # the README: q̇1(0) = 0, q̇_d1(0) = 2π
    assert start_sentence(off).startswith(f"Every iteration starts at q̇1(0) = {v:.3f} rad/s")
    on = _short("paper-constant-force", 1, **{"exercise.initial_state": [0.0, vd, 1.0, 0.0]})
    assert on.ilic.iterations[0].trace.qdot[0, 0] == pytest.approx(vd)
    assert start_sentence(on) == (
        f"Every iteration starts on the desired speed (q̇1(0) = {vd:.3f} rad/s)."
    )


def _readme_band_tolerance() -> float:
    text = " ".join(ROOT.joinpath("README.md").read_text(encoding="utf-8").split())
    m = re.search(r"both within the claim's (\d+) % tolerance", text)
    assert m, "the README's sentence on the band's tolerance"
    return int(m.group(1)) / 100


def _with_bands(res: SessionResult, ilic: float, impedance: float) -> SessionResult:
    runs = dict(res.runs)
    for name, band in (("ilic", ilic), ("impedance", impedance)):
        run = runs[name]
        last = run.iterations[-1]
        metrics = dataclasses.replace(last.metrics, force_band=band)
        its = (*run.iterations[:-1], dataclasses.replace(last, metrics=metrics))
        runs[name] = dataclasses.replace(run, iterations=its)
    return dataclasses.replace(res, runs=runs)


def test_the_band_claim_is_met_just_inside_the_readmes_tolerance_and_not_just_outside() -> None:
    tol = _readme_band_tolerance()
    quiet = _short("paper-variable-force", 2, **{"disturbance.amplitude": 0.0})
    pi, pm = PAPER_BAND["ilic"], PAPER_BAND["impedance"]
    assert f"within {tol:.0%} of the paper's value" in band_quiet(quiet).tolerance
    inside = band_quiet(_with_bands(quiet, pi * (1 + 0.99 * tol), pm * (1 - 0.99 * tol)))
    assert inside.verdict == REPRODUCED
    for ilic, impedance in ((pi * (1 + 1.01 * tol), pm), (pi, pm * (1 + 1.01 * tol))):
        outside = band_quiet(_with_bands(quiet, ilic, impedance))
        assert outside.verdict != REPRODUCED
    assert band_quiet(_with_bands(quiet, pm, pi)).verdict == NOT_REPRODUCED  # ordering broken


def test_the_heading_above_the_charts_names_the_spasm_of_the_iteration_shown() -> None:
    """The line above the trace charts says when the iteration on screen has a spasm, with its
    window from the config, and says nothing of it for the other iterations."""
    from rehab_dashboard.core.limb import spasm_active
    from rehab_dashboard.reporting.figures.traces import trace_heading

    cfg = scenario_config("paper-variable-force").with_overrides(
        {"session.iterations": 3, "limb.spasm_iteration": 2, "limb.spasm_start": 0.25,
         "limb.spasm_duration": 0.3, "limb.spasm_gain": 2.5}
    )  # fmt: skip
    result = run_session(cfg)
    lp = result.config.limb
    runs = tuple(result.runs)
    for k in (1, 2, 3):
        text = trace_heading(result, k, runs)
        assert text.startswith(f"iteration k = {k}")
        window = f"{lp.spasm_start:g}–{lp.spasm_start + lp.spasm_duration:g} s"
        assert (f"— spasm {window}" in text) == spasm_active(lp, k) == (k == 2), text
    assert trace_heading(None, 1, runs).startswith("iteration k = 1")  # nothing on screen yet
