"""Pictures out of the dashboard: every uPlot chart and the 3D view as PNG files.

* **A chart** (:func:`chart_png_html`): a small *⤓ PNG* button under each uPlot chart. uPlot draws
  on a canvas in the page, so the picture is made there, on the click: the chart's canvas (plot,
  axes and ticks as drawn) under its title, above a legend of the series drawn (names and colours
  given by the server from the chart's options, so they are those on screen), downloaded as
  ``<title>.png``. viser offers no hook for this; the button's ``onclick`` is plain script in the
  HTML the server sends, run by the page only when the button is clicked. (The plotly figures
  have their own PNG button in their toolbar.) The script names ``window.URL``: in an inline
  handler a bare ``URL`` is the document's address.
* **The 3D view** (:func:`view_png`): the server asks the page for a render of its current
  camera (viser's ``get_render``), lays it on white and sends it as a PNG download.
"""

from __future__ import annotations

import html
import io
import json
import logging
import re
from collections.abc import Sequence
from typing import Any

import imageio.v3 as iio
import numpy as np

from rehab_dashboard.core.errors import RehabError

__all__ = [
    "PNG_JS",
    "VIEW_MAX_PX",
    "ViewNotSaved",
    "chart_png_html",
    "legend_entries",
    "png_bytes",
    "send_view_png",
    "view_png",
]

log = logging.getLogger(__name__)

VIEW_MAX_PX = 1920
"""The longest side of a saved 3D view [px]."""

PNG_JS = (
    "(function(b){"
    "var u=null;document.querySelectorAll('.uplot').forEach(function(x){"
    "if(x.compareDocumentPosition(b)&Node.DOCUMENT_POSITION_FOLLOWING)u=x;});"
    "if(!u)return;var cv=u.querySelector('canvas'),t=u.querySelector('.u-title');"
    "var title=t?t.textContent:'';var leg=JSON.parse(b.dataset.legend||'[]');"
    "var r=window.devicePixelRatio||1,w=cv.width,head=Math.round(28*r),row=Math.round(18*r),"
    "col=170*r,per=Math.max(1,Math.floor(w/col)),rows=Math.ceil(leg.length/per);"
    "var c=document.createElement('canvas');c.width=w;"
    "c.height=head+cv.height+rows*row+Math.round(8*r);var g=c.getContext('2d');"
    "g.fillStyle='#fff';g.fillRect(0,0,c.width,c.height);g.fillStyle='#222';"
    "g.font='600 '+13*r+'px system-ui, sans-serif';g.textAlign='center';"
    "g.textBaseline='middle';g.fillText(title,w/2,head/2);g.drawImage(cv,0,head);"
    "g.textAlign='left';g.font=12*r+'px system-ui, sans-serif';"
    "leg.forEach(function(e,i){var x=(i%per)*col+8*r,"
    "y=head+cv.height+Math.floor(i/per)*row+row/2+4*r;g.fillStyle=e[1];"
    "g.fillRect(x,y-2*r,16*r,4*r);g.fillStyle='#222';g.fillText(e[0],x+22*r,y);});"
    "var name=(title.replace(/[^A-Za-z0-9]+/g,'-').replace(/^-+|-+$/g,'')||b.dataset.file)"
    "+'.png';"
    "c.toBlob(function(p){var a=document.createElement('a');a.href=window.URL.createObjectURL(p);"
    "a.download=name;document.body.appendChild(a);a.click();"
    "setTimeout(function(){window.URL.revokeObjectURL(a.href);a.remove();},2000);},'image/png');"
    "})(this)"
)
"""The button's script: the chart above the button in the page, drawn with its title and legend
into a new canvas, downloaded as a PNG."""


def legend_entries(series: Sequence[dict[str, Any]]) -> list[tuple[str, str]]:
    """``(label, colour)`` of the series a chart draws, for its picture's legend: the x series,
    the cursor and the spasm band (a fill on the cursor's own scale) left out, hidden ones too."""
    out = []
    for s in series[1:]:
        stroke = s.get("stroke")
        if s.get("scale") == "now" or not isinstance(stroke, str) or s.get("show") is False:
            continue
        out.append((str(s.get("label", "")), stroke))
    return out


def chart_png_html(name: str, series: Sequence[dict[str, Any]]) -> str:
    """The *⤓ PNG* button under a chart drawing ``series`` (``name``: the file's name when the
    chart has no title)."""
    legend = html.escape(json.dumps(legend_entries(series), ensure_ascii=False))
    file = re.sub(r"[^A-Za-z0-9]+", "-", name).strip("-") or "chart"
    return (
        "<div style='text-align:right;margin:-2px 4px 2px'>"
        f"<button type='button' class='rehab-png' data-file='{file}' data-legend='{legend}' "
        "title='Save this chart as a PNG picture' "
        "style='font-size:11px;padding:1px 8px;border:1px solid #b0bec5;border-radius:3px;"
        f'background:#fff;color:#37474f;cursor:pointer\' onclick="{html.escape(PNG_JS)}">'
        "⤓ PNG</button></div>"
    )


def png_bytes(image: np.ndarray) -> bytes:
    """An RGB or RGBA image (``(h, w, 3|4)``, uint8) as PNG bytes, transparency laid on white."""
    a = np.asarray(image)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise ValueError(f"image: shape {a.shape}; allowed: (h, w, 3) or (h, w, 4)")
    if a.shape[2] == 4:
        alpha = a[..., 3:4].astype(np.float32) / 255.0
        rgb = a[..., :3].astype(np.float32) * alpha + 255.0 * (1.0 - alpha)
        a = np.clip(np.rint(rgb), 0, 255).astype(np.uint8)
    buf = io.BytesIO()
    iio.imwrite(buf, a.astype(np.uint8), extension=".png")
    return buf.getvalue()


def view_png(client: Any, *, timeout: float = 20.0) -> bytes:
    """The 3D view of ``client`` as its page shows it now (its camera and size), as PNG bytes."""
    camera = client.camera
    w, h = int(camera.image_width), int(camera.image_height)
    if w <= 0 or h <= 0:
        w, h = 1280, 800
    scale = min(1.0, VIEW_MAX_PX / max(w, h))
    w, h = max(int(w * scale), 16), max(int(h * scale), 16)
    image = client.get_render(height=h, width=w, transport_format="png", timeout=timeout)
    return png_bytes(image)


class ViewNotSaved(RehabError):
    """The page did not send its 3D view (it went, or never answered)."""


def send_view_png(client: Any) -> None:
    """Send the 3D view of ``client`` as ``rehab-3d-view.png``.

    Args:
        client: The viser client whose page draws the view.

    Raises:
        ViewNotSaved: The page did not send its picture (a refusal the tab's guard says).
    """
    try:
        data = view_png(client)
    except Exception as exc:  # the page may be gone or never answer
        log.warning("3D view not saved: %s", exc)
        raise ViewNotSaved(
            f"3D view not saved: the page did not send its picture ({type(exc).__name__})"
        ) from exc
    client.send_file_download("rehab-3d-view.png", data, save_immediately=True)
