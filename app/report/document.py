"""One self-contained HTML file: the sections, the print style, plotly.js inlined once, and each figure's
data in its own JSON block drawn by a few lines of script. Nothing is fetched: no CDN, no font, no style
sheet from elsewhere, so the file opens offline, from a mail attachment or a USB stick.

The Plotly template every builder shares (app/figures/common.py) is written once, not once per figure.
"""

from __future__ import annotations

import json
from importlib.metadata import PackageNotFoundError, version
from importlib.resources import files

import plotly.graph_objects as go
import plotly.io as pio
from plotly.offline import get_plotlyjs

from ..figures.common import TEMPLATE
from . import figures, sections
from .inputs import ReportInput

#: Plotly's configuration for every figure: no mode bar (its buttons do nothing on paper).
PLOT_CONFIG = {"displayModeBar": False, "responsive": False, "scrollZoom": False}
DRAW_SCRIPT = """
(function () {
  var template = JSON.parse(document.getElementById("plotly-template").textContent);
  var config = JSON.parse(document.getElementById("plotly-config").textContent);
  document.querySelectorAll("script.figure-data").forEach(function (block) {
    var fig = JSON.parse(block.textContent);
    fig.layout.template = template;
    Plotly.newPlot(block.dataset.target, fig.data, fig.layout, config);
  });
})();
"""


def _script_json(value: object) -> str:
    """JSON safe inside a <script> block ("</" cannot close it early)."""
    return json.dumps(value, separators=(",", ":")).replace("</", "<\\/")


class FigureSheet:
    """The figures of one page, numbered in the order they are embedded."""

    def __init__(self) -> None:
        self.blocks: list[str] = []

    def embed(self, fig: go.Figure, caption: str) -> str:
        """The figure's place in the page; its data goes to a JSON block drawn when the page loads."""
        target = f"figure-{len(self.blocks) + 1}"
        data = json.loads(pio.to_json(fig, validate=False))
        data["layout"].pop("template", None)
        self.blocks.append(
            f'<script type="application/json" class="figure-data" data-target="{target}">'
            f"{_script_json({'data': data['data'], 'layout': data['layout']})}</script>"
        )
        return (
            f'<figure class="figure"><div class="plot" id="{target}"></div>'
            f"<figcaption>{sections.esc(caption)}</figcaption></figure>"
        )


def _version() -> str:
    try:
        return version("drilldiag")
    except PackageNotFoundError:
        return "(not installed)"


def build_report(inp: ReportInput) -> str:
    """The report of one diagnosis as one HTML document (text)."""
    d = inp.diagnosis
    drawn = min(len(d.events), figures.MAX_EVENT_FIGURES)
    points = figures.points_per_trace(drawn)
    sheet = FigureSheet()
    overview = sheet.embed(
        figures.overview_figure(d, points),
        "Detection and localization statistics g(k) over the whole log against their thresholds h "
        "(dashed); events shaded in their type's colour, grey where detection was suspended.",
    )
    weibull = figures.calibration_figure(d, inp.calibration, points)
    weibull_html = (
        sheet.embed(
            weibull,
            "Weibull probability plot (Fig. 10) of the detection statistic under H0: a Weibull law is a "
            "straight line of slope β; the dashed line is the threshold h.",
        )
        if weibull is not None
        else ""
    )
    body = [
        sections.header_section(inp, _version()),
        sections.contents_section(drawn),
        sections.events_section(inp, drawn, overview),
        sections.log_section(inp),
        sections.well_section(inp),
        sections.calibration_section(inp, weibull_html),
    ]
    for i, event in enumerate(d.events[:drawn]):
        shown = figures.event_figures(inp.log, d, inp.calibration.h0_band, inp.well, event, points)
        body.append(sections.event_section(inp, i, shown, sheet.embed))
    body.append(sections.method_section())
    css = files(__package__).joinpath("report.css").read_text(encoding="utf-8")
    template = pio.templates[TEMPLATE].to_plotly_json()
    return "\n".join(
        [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            '<meta name="viewport" content="width=device-width, initial-scale=1">',
            f"<title>drilldiag report: {sections.esc(inp.log_name)}</title>",
            f"<style>{css}</style>",
            f"<script>{get_plotlyjs()}</script>",
            "</head><body>",
            *body,
            f'<script type="application/json" id="plotly-template">{_script_json(template)}</script>',
            f'<script type="application/json" id="plotly-config">{_script_json(PLOT_CONFIG)}</script>',
            *sheet.blocks,
            f"<script>{DRAW_SCRIPT}</script>",
            "</body></html>",
        ]
    )
