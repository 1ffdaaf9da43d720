"""Pictures out of the dashboard: the PNG of the 3D view and each chart's PNG button."""

from __future__ import annotations

import html
import io
import json

import imageio.v3 as iio
import numpy as np
import pytest

from rehab_dashboard.dashboard.panel.exports import chart_png_html, legend_entries, png_bytes
from rehab_dashboard.reporting import figures as plots
from rehab_dashboard.reporting.figures.convergence import CONVERGENCE_CHARTS, convergence_options
from rehab_dashboard.reporting.style import colour


def test_png_lays_transparency_on_white_and_keeps_opaque_pixels() -> None:
    rgba = np.zeros((4, 6, 4), dtype=np.uint8)
    rgba[0, 0] = (255, 0, 0, 255)  # opaque red
    rgba[1, 1] = (0, 0, 255, 128)  # half blue
    back = iio.imread(io.BytesIO(png_bytes(rgba)), extension=".png")
    assert back.shape == (4, 6, 3)
    assert tuple(back[0, 0]) == (255, 0, 0) and tuple(back[2, 2]) == (255, 255, 255)
    assert tuple(back[1, 1]) == (127, 127, 255)
    with pytest.raises(ValueError, match="allowed: \\(h, w, 3\\)"):
        png_bytes(np.zeros((4, 4)))


def test_a_charts_picture_legend_is_what_the_chart_draws() -> None:
    opts = plots.trace_options(plots.CHARTS[0], ("impedance",), 1)
    assert legend_entries(opts["series"]) == [
        ("traditional", colour("impedance")),
        ("F_kd traditional", colour("impedance")),
    ]
    conv = convergence_options(CONVERGENCE_CHARTS[8], ("ilic", "impedance"))
    names = [name for name, _ in legend_entries(conv["series"])]
    assert names == ["ILIC", "traditional", "safety flag (session.torque_limit)"]
    button = chart_png_html("robot torque τ", opts["series"])
    legend = button.split("data-legend='")[1].split("'")[0]
    assert json.loads(html.unescape(legend)) == [list(e) for e in legend_entries(opts["series"])]
    assert "data-file='robot-torque'" in button and ">⤓ PNG</button>" in button
