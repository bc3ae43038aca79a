"""Colours, fonts and the figure factory shared by the views (readable on a projector)."""
from __future__ import annotations

import math

import panel as pn
from bokeh.core.property.vectorization import value
from bokeh.models import GlyphRenderer, HoverTool, Legend, LegendItem, Range1d
from bokeh.plotting import figure

import ftc_core

from .views.sources import set_changed

# Okabe-Ito colours, distinguishable with the common colour-vision deficiencies
ACTUATOR_COLORS = ("#0072B2", "#D55E00")          # actuator / output 1, 2
ESTIMATE_COLORS = ("#56B4E9", "#E69F00")          # estimates of the faults 1, 2
NEUTRAL = "#7f7f7f"

CLASS_NAMES = (ftc_core.ACCOMMODABLE, ftc_core.DYNAMICALLY_SEVERE, ftc_core.SEVERE)
CLASS_COLORS = {ftc_core.NO_FAULT: "#9ecae1",
                ftc_core.ACCOMMODABLE: "#35978f",          # teal: apart from severe for every colour vision
                ftc_core.DYNAMICALLY_SEVERE: "#f0a000",
                ftc_core.SEVERE: "#d7301f"}
CLASS_MARKERS = {ftc_core.NO_FAULT: "circle",
                 ftc_core.ACCOMMODABLE: "circle",
                 ftc_core.DYNAMICALLY_SEVERE: "triangle",
                 ftc_core.SEVERE: "square_x"}
CLASS_SYMBOLS = {ftc_core.NO_FAULT: "\u25CB",                  # white circle
                 ftc_core.ACCOMMODABLE: "\u2714",              # check mark
                 ftc_core.DYNAMICALLY_SEVERE: "\u25B2",        # triangle
                 ftc_core.SEVERE: "\u2716"}                    # heavy cross

INFEASIBLE = "plan infeasible"                       # the badge's word for a plan that saturates without a fault
CLASS_COLORS[INFEASIBLE], CLASS_MARKERS[INFEASIBLE], CLASS_SYMBOLS[INFEASIBLE] = "#c2a5cf", "diamond", "\u26A0"
OFF_COLOR = "#bdbdbd"                                # FTC switched off
HIDDEN = "?"                                         # a class (or action) kept from sight while the class votes on it
VERDICT_COLORS = {ftc_core.TRACKED: "#a6dba0", ftc_core.SATURATED: "#fdb863", ftc_core.FAILED: "#f4a582"}
VERDICT_MARKERS = {ftc_core.TRACKED: "circle", ftc_core.SATURATED: "triangle", ftc_core.FAILED: "square_x"}
"""The shape of each verdict on a map (the campaign's), as the classes' from mild to severe."""
MARKER_SYMBOLS = {"circle": "\u25CB", "hex": "\u2B21", "triangle": "\u25B3", "square_x": "\u22A0",
                  "diamond": "\u25C7"}
"""A Bokeh marker as a character, for a legend written in HTML."""
# behind words (the badge, the timeline's class cells): light tints of the class colours, under TEXT_ON_TINT
# at >= 10:1 in either theme (WCAG 1.4.3); the plots keep the saturated colours above
CLASS_TINTS = {ftc_core.NO_FAULT: "#c6dbef", ftc_core.ACCOMMODABLE: "#b4e0da", ftc_core.DYNAMICALLY_SEVERE: "#fdd49e",
               ftc_core.SEVERE: "#f7b0a4", INFEASIBLE: "#ddd0e8"}
OFF_TINT = "#d9d9d9"
TEXT_ON_TINT = "#111111"
DISAGREE_COLORS = {"default": "#a50026", "dark": "#ff9e9e"}   # the disagreement sentence: >= 5.8:1 on each theme

TITLE_SIZE, LABEL_SIZE, TICK_SIZE, LEGEND_SIZE = "13pt", "12pt", "11pt", "11pt"
TOOLS = "pan,wheel_zoom,box_zoom,reset,save"
TEXT_STYLE = {"font-size": "var(--ftc-text-size, 15px)", "line-height": "1.45"}   # explanations beside the plots
# (--ftc-text-size: larger in presentation mode, app/present.py)

FOCUS_RING, FOCUS_HALO = "#0b3d62", "#ffffff"
FOCUS_CSS = (f"*:focus-visible {{outline: 3px solid {FOCUS_RING} !important; outline-offset: 1px; "
             f"box-shadow: 0 0 0 7px {FOCUS_HALO} !important; transition: none !important;}}")
"""The keyboard focus: a dark ring in a white halo, one of them >= 3:1 on any background (WCAG 2.4.7, 1.4.11)."""


NARROW_WIDTH = 900
"""Below this width [CSS px] (a phone, a tablet upright, a 1280 px screen zoomed to 200 %) the page is one column."""
VIEWPORT = "width=device-width, initial-scale=1"
NARROW_CSS = f"""
@media (max-width: {NARROW_WIDTH}px) {{
  html body {{ height: auto !important; overflow-y: auto !important; }}
  body #container.vh-100.overflow-hidden {{ height: auto !important; overflow: visible !important; }}
  body .navbar a.title {{ white-space: normal !important; font-size: 1.15em !important; max-width: 100%; }}
  body #header-items {{ flex-wrap: wrap; min-width: 0; margin-left: 0; }}
  body #content.row.overflow-hidden {{ flex-direction: column; flex-wrap: nowrap; overflow: visible !important;
                                      height: auto !important; margin: 0; }}
  body #content > #sidebar.sidenav {{ max-width: none !important; width: 100% !important; height: auto !important;
                                      overflow: visible !important; flex: none; }}
  body #content > #main {{ width: 100% !important; max-width: 100% !important; height: auto !important;
                           overflow: visible !important; flex: none; }}
}}"""
"""The template's sidebar above the plots on narrow screens, the page scrolling as a whole (nothing cut off)."""
NARROW_COLUMNS = (f"@media (max-width: {NARROW_WIDTH}px) {{ .bk-panel-models-layout-Column "
                  f"{{ flex: 1 1 100% !important; }} }}")
"""In the main area's FlexBox: one column of plots on a narrow screen (a tablet's titles whole)."""


class AccessibleBootstrap(pn.theme.Bootstrap):
    """Panel's Bootstrap design, with :data:`FOCUS_CSS` in every widget, tab list and card."""

    modifiers = {cls: {"stylesheets": [pn.theme.base.Inherit, FOCUS_CSS]}
                 for cls in (pn.widgets.Widget, pn.layout.Tabs, pn.layout.Card)}


def make_figure(name: str, title: str, x_label: str, y_label: str, *, x_range=None, y_range=None,
                height: int = 280, tools: str = TOOLS, **kwargs):
    """A Bokeh figure with the dashboard's fonts and tools.

    Parameters
    ----------
    name : str
        Model name, to find the figure in the page's Bokeh document.
    title, x_label, y_label : str
    x_range, y_range : bokeh Range, optional
        Shared ranges link axes between figures; default ``Range1d(0, 1)``.
    height : int
        Height in pixels; the width stretches.
    tools : str
        Toolbar (the save tool exports a PNG); hover is added by :func:`add_hover`.
    """
    p = figure(name=name, title=title, x_axis_label=x_label, y_axis_label=y_label,
               x_range=x_range if x_range is not None else Range1d(0, 1),
               y_range=y_range if y_range is not None else Range1d(0, 1),
               height=height, sizing_mode="stretch_width", tools=tools,
               active_scroll=None, toolbar_location="right", **kwargs)
    p.title.text_font_size = TITLE_SIZE
    for ax in (p.xaxis, p.yaxis):
        ax.axis_label_text_font_size = LABEL_SIZE
        ax.major_label_text_font_size = TICK_SIZE
    p.min_border_left = 70
    return p


def add_hover(p, renderers, tooltips, mode: str = "vline") -> None:
    """One hover tool on ``renderers`` of ``p`` showing ``tooltips``."""
    p.add_tools(HoverTool(renderers=list(renderers), tooltips=tooltips, mode=mode))


def legend_glyph(p, source, glyph, label: str) -> GlyphRenderer:
    """Draw ``glyph`` from ``source`` on ``p``, listed in its legend under ``label`` (one entry per label).

    Unlike ``figure.line`` and its kin, this adds no selection, non-selection and muted copies of the
    glyph (two models more per renderer, a page's build and pull the dearer): these renderers are never
    selected and their legend hides rather than mutes, and BokehJS derives the copies itself if needed
    (``"auto"``). The legend is made on the first call; :func:`style_legend` places it.
    """
    renderer = p.add_glyph(source, glyph)
    legend = next((m for m in p.center if isinstance(m, Legend)), None)
    if legend is None:
        legend = Legend()
        p.add_layout(legend)
    item = next((i for i in legend.items if i.label == value(label)), None)
    if item is None:
        legend.items.append(LegendItem(label=value(label), renderers=[renderer]))
    else:
        item.renderers.append(renderer)
    return renderer


def style_legend(p, place: str = "right", ncols: int = 1) -> None:
    """Move the legend of ``p`` outside the data (``place``: right or below); readable and
    clickable (a click hides or shows a series)."""
    legend = p.legend[0]
    p.center = [r for r in p.center if r is not legend]
    p.add_layout(legend, place)
    legend.click_policy = "hide"
    legend.label_text_font_size = LEGEND_SIZE
    legend.spacing = 0
    legend.padding = 4
    legend.ncols = ncols
    legend.glyph_width = 30
    legend.inactive_fill_color = NEUTRAL          # hidden series: greyed, in either theme
    legend.inactive_fill_alpha = 0.35


def explained(*panes, text: str) -> pn.Column:
    """A view: its plot(s) first, so they stay in sight on a projector, and the sentence that
    explains them below."""
    return pn.Column(*panes, pn.pane.Markdown(text, margin=(0, 10), styles=TEXT_STYLE, css_classes=["ftc-explain"]),
                     sizing_mode="stretch_width")


def nice_bounds(lo: float, hi: float, pad: float = 0.08) -> tuple[float, float]:
    """``[lo, hi]`` padded by ``pad`` of its span (a unit span if degenerate)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return -1.0, 1.0
    span = hi - lo
    if span < 1e-9:
        span = max(abs(hi), 1.0) * 0.5
    return lo - pad * span, hi + pad * span


def update_range(rng: Range1d, lo: float, hi: float, shrink: float = 0.35) -> None:
    """Keep ``rng`` while ``[lo, hi]`` fits in it and fills at least ``shrink`` of it.

    Axes then stay still for small changes instead of jumping on every run.
    """
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return
    start, end = rng.start, rng.end
    fits = start <= lo and hi <= end
    if fits and (hi - lo) >= shrink * (end - start):
        return
    start, end = nice_bounds(lo, hi)
    set_changed(rng, start=start, end=end)
