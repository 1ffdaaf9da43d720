"""The dashboard's figures: uPlot traces (options stable, data small), the convergence panel
(units on every axis, decades on log axes, peak |τ| with its limits, a cursor that leaves the
data alone), the control surface and the membership functions."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest

from rehab_dashboard.core.config import Config
from rehab_dashboard.core.simulation import SessionResult, run_session
from rehab_dashboard.library.scenarios import scenario_config
from rehab_dashboard.reporting import figures as plots
from rehab_dashboard.reporting.figures.convergence import (
    CONVERGENCE_CHARTS,
    LOG_LABELS,
    convergence_data,
    convergence_extras,
    convergence_options,
    log_axis,
)
from rehab_dashboard.reporting.numbers import fmt, fmt_diff
from rehab_dashboard.reporting.style import COLOURS, FONT_PX, metric_label

UPDATE_BUDGET = 200_000
"""Bytes of figure data one dashboard update may send to one client."""

BOTH = ("ilic", "impedance")


@pytest.fixture(scope="module")
def recovering(warmed: Config) -> SessionResult:
    return run_session(scenario_config("recovering-patient"))


@pytest.fixture(scope="module")
def variable(warmed: Config) -> SessionResult:
    return run_session(warmed)


def _axis_titles(fig) -> dict[str, str]:
    layout = fig.to_dict()["layout"]
    out = {}
    for name, axis in layout.items():
        if (name.startswith("xaxis") or name.startswith("yaxis")) and isinstance(axis, dict):
            title = axis.get("title", {})
            out[name] = title.get("text", "") if isinstance(title, dict) else str(title)
    return out


def test_decimation_keeps_extremes_and_bounds_the_points() -> None:
    y = np.sin(np.linspace(0, 20, 1000))
    y[517] = 9.0  # a one-sample spike
    y[123] = -9.0
    idx = plots.decimation_indices(y, 200)
    assert len(idx) <= 200
    assert 517 in idx and 123 in idx
    assert idx[0] == 0 and idx[-1] == 999
    assert np.all(np.diff(idx) > 0)
    assert len(plots.decimation_indices(y[:150], 200)) == 150


def test_envelope_keeps_every_series_extremes_on_one_x() -> None:
    t = np.linspace(0, 1, 1001)
    a, b = np.sin(20 * t), np.cos(7 * t)
    a[400], b[777] = 5.0, -5.0
    x, (ea, eb) = plots.envelope(t, [a, b], 300)
    assert len(x) <= 300 and len(ea) == len(eb) == len(x)
    assert np.all(np.diff(x) >= 0)
    assert ea.max() == 5.0 and eb.min() == -5.0
    assert ea.min() == pytest.approx(a.min()) and eb.max() == pytest.approx(b.max())


def test_trace_options_name_the_controllers_and_carry_units() -> None:
    for chart in plots.CHARTS:
        opts = plots.trace_options(chart, BOTH, 1)
        labels = [s["label"] for s in opts["series"]]
        assert labels[0] == "t [s]" and labels[-1] == "now"
        assert "ILIC" in labels and "traditional" in labels
        x_axis, y_axis = opts["axes"]
        assert x_axis["label"] == "t [s]" and "[" in y_axis["label"] and "]" in y_axis["label"]
        assert f"{FONT_PX}px" in y_axis["font"] and FONT_PX >= 11
        assert opts["scales"]["x"]["time"] is False  # seconds, not dates
        assert opts["cursor"]["drag"]["x"]  # drag to zoom
        colours = {s["label"]: s.get("stroke") for s in opts["series"]}
        assert colours["ILIC"] == COLOURS["ilic"] and colours["traditional"] == COLOURS["impedance"]
    tau = plots.trace_options(plots.CHARTS[1], BOTH, 2)
    assert "τ" in tau["title"] and "joint 2" in tau["title"]


@pytest.mark.parametrize("chart", plots.CHARTS, ids=lambda c: c.key)
def test_trace_data_match_the_options_and_the_samples(
    chart: plots.Chart, variable: SessionResult
) -> None:
    data = plots.trace_data(variable, 3, chart, BOTH, 2, cursor=0.4)
    opts = plots.trace_options(chart, BOTH, 2)
    assert len(data) == len(opts["series"])
    assert len({len(a) for a in data}) == 1 and len(data[0]) <= plots.TRACE_POINTS + 2
    tr = variable.ilic.iterations[2].trace
    want = {"F": tr.F[:, 1], "tau": tr.tau[:, 1], "pos": tr.qd[:, 1] - tr.q[:, 1]}.get(
        chart.key, tr.qdot[:, 1]
    )
    assert np.nanmax(data[1]) == pytest.approx(want.max())
    assert np.nanmin(data[1]) == pytest.approx(want.min())
    now = data[-1]
    assert np.isfinite(now).sum() == 2 and np.allclose(data[0][np.isfinite(now)], 0.4)


def test_trace_data_without_the_iteration_are_nan_and_the_heading_says_so(
    variable: SessionResult,
) -> None:
    data = plots.trace_data(variable, 99, plots.CHARTS[0], BOTH, 1)
    assert all(np.isnan(a).all() for a in data[1:])
    assert "no data for ILIC, traditional" in plots.trace_heading(variable, 99, BOTH)
    assert plots.trace_heading(variable, 3, BOTH) == "iteration k = 3"


def test_iteration_csv_has_every_sample_with_units(variable: SessionResult) -> None:
    text = plots.iteration_csv(variable, 2, BOTH)
    lines = text.splitlines()
    head = lines[0].split(",")
    assert head[:3] == ["controller", "k [1]", "t [s]"] and "tau1 [N·m]" in head
    n = len(variable.ilic.iterations[1].trace.t)
    assert len(lines) == 1 + 2 * n
    row = lines[1 + n + 5].split(",")
    assert row[0] == "traditional" and row[1] == "2"
    tau1 = float(row[head.index("tau1 [N·m]")])
    assert tau1 == variable.impedance.iterations[1].trace.tau[5, 0]


def test_convergence_figure_has_a_point_per_iteration(recovering: SessionResult) -> None:
    fig = plots.convergence_figure(recovering, selected=5)
    assert all(len(t.x) == 12 for t in fig.data)
    y_titles = [v for k, v in _axis_titles(fig).items() if k.startswith("yaxis")]
    assert len(y_titles) == 10 and all("[" in v for v in y_titles)
    lines = [s for s in fig.layout.shapes if s.type == "line" and s.xref != "x9 domain"]
    assert lines and all(s.x0 == 5 for s in lines)
    spasm = [s for s in fig.layout.shapes if s.type == "rect"]
    assert spasm and spasm[0].x0 == pytest.approx(7.5)
    layout = fig.to_dict()["layout"]
    for i in (1, 2, 3):  # log axes: decades only
        axis = layout[f"yaxis{'' if i == 1 else i}"]
        assert axis["type"] == "log" and axis["dtick"] == 1
    assert {t.name for t in fig.data} == {"ILIC", "traditional"}


def test_convergence_shows_peak_torque_with_both_limits(recovering: SessionResult) -> None:
    cfg = recovering.config.with_overrides({"robot.torque_max": 40.0})
    result = run_session(cfg.with_overrides({"session.iterations": 3}))
    fig = plots.convergence_figure(result, selected=1)
    peak = [t for t in fig.data if t.yaxis == "y9"]
    assert len(peak) == 2
    assert np.allclose(peak[0].y, result.ilic.metric("peak_torque"), rtol=1e-6)
    limits = {s.y0 for s in fig.layout.shapes if s.yref == "y9"}
    assert limits == {result.config.session.torque_limit, 40.0}


def test_moving_the_cursor_keeps_the_data_and_its_revision(recovering: SessionResult) -> None:
    a = plots.convergence_figure(recovering, selected=2).to_dict()
    b = plots.convergence_figure(recovering, selected=9).to_dict()
    assert a["layout"]["datarevision"] == b["layout"]["datarevision"]
    assert json.dumps(a["data"], default=str) == json.dumps(b["data"], default=str)
    assert a["layout"]["shapes"] != b["layout"]["shapes"]
    other = plots.convergence_figure(run_session(recovering.config.with_overrides(
        {"session.iterations": 3})), selected=2).to_dict()  # fmt: skip
    assert other["layout"]["datarevision"] != a["layout"]["datarevision"]


def _conv(result, panel: int, selected: int | None = None, controllers=BOTH):
    chart = next(c for c in CONVERGENCE_CHARTS if c.panel == panel)
    extras = convergence_extras(result)
    opts = convergence_options(chart, controllers, extras)
    data = convergence_data(result, chart, controllers, selected=selected, extras=extras)
    return chart, opts, data


def test_convergence_charts_match_the_figure_panels_and_their_options() -> None:
    titles = [c.title for c in CONVERGENCE_CHARTS]
    assert len(titles) == 10 and "force error RMS; band ···" in titles
    for chart in CONVERGENCE_CHARTS:
        opts = convergence_options(chart, BOTH)
        assert "[" in opts["axes"][1]["label"] and opts["axes"][0]["label"] == "iteration k [–]"
        assert opts["legend"]["show"] is False  # one legend above the charts
        labels = [s["label"] for s in opts["series"]]
        assert labels[1] == "ILIC" and labels[-1] == "k shown"
        assert ("traditional" in labels) == (chart.panel != 6)  # ε: ILIC's own
        assert (opts["scales"].get("y", {}).get("distr") == 3) == (chart.panel in (1, 2, 3))
    for panel in (9, 10):  # |τ| and a share of samples start at 0, as in the plotly figure
        zero = convergence_options(CONVERGENCE_CHARTS[panel - 1], BOTH)["scales"]["y"]["range"]
        assert zero["min"]["soft"] == 0.0 and zero["min"]["mode"] == 1
    eps = next(c for c in CONVERGENCE_CHARTS if c.panel == 6)
    assert [s["label"] for s in convergence_options(eps, BOTH)["series"]][1:-1] == ["ILIC"]


@pytest.mark.parametrize("panel", range(1, 11))
def test_convergence_data_are_the_measures_with_a_cursor_at_k(
    recovering: SessionResult, panel: int
) -> None:
    chart, opts, data = _conv(recovering, panel, selected=5)
    assert len(data) == len(opts["series"]) and len({len(a) for a in data}) == 1
    x, now = data[0], data[-1]
    assert np.all(np.diff(x) >= 0)
    drawn = np.isfinite(now)
    assert drawn.sum() == 2 and np.all(x[drawn] == 5) and set(now[drawn]) == {0.0, 1.0}
    metric, _ = chart.metrics[0]
    expected = recovering.ilic.metric(metric) * (100.0 if metric == "saturation" else 1.0)
    on_k = np.isin(x, np.arange(1, 13)) & ~drawn
    assert np.allclose(data[1][on_k], expected, equal_nan=True)


def test_convergence_cursor_moves_without_changing_the_measures(recovering) -> None:
    _, _, a = _conv(recovering, 1, selected=2)
    _, _, b = _conv(recovering, 1, selected=9)
    assert not np.array_equal(a[-1], b[-1], equal_nan=True)
    for ya, yb in zip(a[1:-1], b[1:-1], strict=True):
        keep_a, keep_b = np.isfinite(a[-1]), np.isfinite(b[-1])
        assert np.array_equal(ya[~keep_a], yb[~keep_b], equal_nan=True)


def test_convergence_shades_the_spasm_iteration(recovering: SessionResult) -> None:
    assert convergence_extras(recovering).spasm == 8
    _, opts, data = _conv(recovering, 2)
    band = data[[s["label"] for s in opts["series"]].index("spasm")]
    x = data[0]
    assert np.all(band[(x > 7.5) & (x < 8.5)] == 1.0) and np.all(band[(x < 7.5) | (x > 8.5)] == 0)
    assert {tuple(band[x == 7.5]), tuple(band[x == 8.5])} == {(0.0, 1.0), (1.0, 0.0)}


def test_convergence_peak_torque_has_both_limits(recovering: SessionResult) -> None:
    cfg = recovering.config.with_overrides({"robot.torque_max": 40.0, "session.iterations": 3})
    result = run_session(cfg)
    _, opts, data = _conv(result, 9)
    labels = [s["label"] for s in opts["series"]]
    assert np.allclose(data[1], result.ilic.metric("peak_torque"))
    safety = data[labels.index("safety flag (session.torque_limit)")]
    actuator = data[labels.index("actuator limit (robot.torque_max)")]
    assert np.all(safety == result.config.session.torque_limit) and np.all(actuator == 40.0)
    _, opts, _ = _conv(recovering, 9)
    assert "actuator limit (robot.torque_max)" not in [s["label"] for s in opts["series"]]


def test_convergence_log_charts_leave_out_values_that_a_log_axis_cannot_draw(recovering) -> None:
    class Run:
        iterations = (1, 2, 3)

        @staticmethod
        def metric(name):
            return np.array([1e-3, 0.0, -1.0])

    result = types.SimpleNamespace(
        config=recovering.config.with_overrides({"session.iterations": 3}),
        runs={"ilic": Run(), "impedance": Run()},
    )
    chart = CONVERGENCE_CHARTS[0]
    data = convergence_data(result, chart, BOTH, extras=plots.convergence.Extras())  # type: ignore[arg-type]
    assert data[1][0] == 1e-3 and np.isnan(data[1][1:]).all()


def test_convergence_without_a_result_draws_nothing() -> None:
    for chart in CONVERGENCE_CHARTS:
        data = convergence_data(None, chart, BOTH)
        assert len(data) == len(convergence_options(chart, BOTH)["series"])
        assert all(np.isnan(a).all() for a in data[1:] if chart.panel != 9)


def test_surface_shows_the_numbered_path(recovering: SessionResult) -> None:
    fig = plots.surface_figure(recovering.config.fuzzy.rules, recovering, selected=4)
    heat, path, ring = fig.data
    assert heat.type == "heatmap" and np.shape(heat.z) == (41, 41)
    # numbers on the first, the selected and the last point; every point's k on hover
    assert list(path.text) == ["2", "", "4", *[""] * 7, "12"]
    assert list(path.customdata) == list(range(2, 13))
    m = recovering.ilic.metrics[3]
    assert ring.x[0] == pytest.approx(m.x_f, abs=1e-6)
    assert ring.y[0] == pytest.approx(m.x_t, abs=1e-6)
    titles = _axis_titles(fig)
    assert "x_F" in titles["xaxis"] and "x_T" in titles["yaxis"]


def test_surface_without_adaptation_explains_the_missing_path(variable: SessionResult) -> None:
    fig = plots.surface_figure(variable.config.fuzzy.rules, variable)
    assert len(fig.data) == 1
    assert "adaptation off" in fig.layout.title.text


def test_surface_follows_the_rules(variable: SessionResult) -> None:
    rules = list(variable.config.fuzzy.rules)
    a = plots.surface_figure(rules).to_json()
    rules[12] = "PB"
    assert plots.surface_figure(rules).to_json() != a


def test_membership_figure_has_five_terms_per_variable() -> None:
    fig = plots.membership_figure()
    assert len(fig.data) == 10
    assert {t.name for t in fig.data} == {"NB", "NS", "ZE", "PS", "PB"}


def test_every_dashboard_figure_has_a_png_toolbar() -> None:
    config = plots.PLOT_CONFIG
    assert config["displayModeBar"] is True
    assert config["toImageButtonOptions"]["format"] == "png"
    assert "toImage" not in config.get("modeBarButtonsToRemove", [])


def test_one_update_fits_the_budget(recovering: SessionResult) -> None:
    traces = sum(
        a.astype(np.float64).nbytes
        for chart in plots.CHARTS
        for a in plots.trace_data(recovering, 8, chart, BOTH, 1, cursor=0.5)
    )
    convergence = sum(
        a.astype(np.float64).nbytes
        for chart in CONVERGENCE_CHARTS
        for a in convergence_data(recovering, chart, BOTH, selected=8)
    )
    figures = [plots.surface_figure(recovering.config.fuzzy.rules, recovering, selected=8)]
    total = traces + convergence + sum(plots.figure_bytes(f) for f in figures)
    assert total < UPDATE_BUDGET, f"{total} bytes"


def test_words_and_numbers() -> None:
    assert metric_label("force_rms") == "force error RMS [N·m]"
    assert metric_label("ttr") == "tracking ratio TTR [–]"
    assert fmt(None) == fmt(float("nan")) == "—"
    assert fmt(True) == "yes" and fmt(3) == "3" and fmt(0.123456) == "0.1235"
    assert fmt(["PB", "ZE"]) == "PB ZE" and fmt("x" * 50, width=10) == "x" * 9 + "…"
    assert fmt_diff(1.0, 1.5) == "+0.5" and fmt_diff(None, 1.0) == "—"


@pytest.mark.parametrize(
    ("values", "splits", "labels"),
    [
        ([0.017, 0.57], (0.01, 0.1, 1.0), ("0.01", "0.1", "1")),
        ([0.2, 0.5], (0.1, 0.2, 0.5, 1.0), ("0.1", "0.2", "0.5", "1")),
        ([5e-4, 0.02], (1e-4, 1e-3, 0.01, 0.1), ("0.0001", "0.001", "0.01", "0.1")),
        ([1e-5, 100.0], (1e-5, 0.01, 10.0, 1e4), ("1e-5", "0.01", "10", "10000")),
    ],
)
def test_a_log_axis_labels_a_few_decades_around_the_values(values, splits, labels) -> None:
    axis = log_axis([np.array(values), np.array([np.nan, -1.0, 0.0])])
    assert axis is not None
    assert axis["splits"] == pytest.approx(splits) and axis["values"] == labels
    assert axis["range"] == (axis["splits"][0], axis["splits"][-1])
    assert axis["range"][0] <= min(values) and max(values) <= axis["range"][1]
    assert len(axis["values"]) <= LOG_LABELS
    assert log_axis([np.array([np.nan, 0.0])]) is None


def test_convergence_log_axes_follow_the_result(recovering: SessionResult) -> None:
    chart = CONVERGENCE_CHARTS[0]
    plain = convergence_options(chart, BOTH)
    assert "splits" not in plain["axes"][1]  # no result: uPlot's own until data come
    opts = convergence_options(chart, BOTH, convergence_extras(recovering), recovering)
    values = np.concatenate([recovering.runs[n].metric(m) for n in BOTH for m, _ in chart.metrics])
    lo, hi = opts["scales"]["y"]["range"]
    assert lo <= values.min() and values.max() <= hi and hi / lo <= 10**LOG_LABELS
    assert opts["axes"][1]["splits"][0] == lo and opts["axes"][1]["splits"][-1] == hi
    assert opts["padding"][0] >= 8  # room for the top label
