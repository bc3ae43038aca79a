"""The Campaign view: two parameters varied around the current scenario, run in the background, explored.

A campaign (:class:`ftc_core.campaign.Campaign`) runs on a small pool of worker
processes shared by the server's sessions (:func:`campaign_pool`), driven from a
thread of its own, so the page and the live simulation stay responsive; its
progress and result are published on the session's event loop. A campaign is
limited to :data:`CAMPAIGN_BUDGET` cases and a session runs one at a time; the
Cancel button stops it within a chunk of cases and shows what was done.

The result is drawn with HoloViews: the map of the verdict or the class over
the two parameters (one image, however many cases: no point glyph per case, so
Bokeh draws it at any size the budget allows), the cells where the online class
differs from the static one crossed, and the confusion of the offline class with
the verdict. A click on a cell loads its case into the live simulation.
"""
from __future__ import annotations

import json
import threading
from concurrent.futures import ProcessPoolExecutor
from functools import partial

import holoviews as hv
import numpy as np
import panel as pn
import param
from bokeh.models import CustomJSHover
from holoviews.plotting.util import process_cmap

from ..jobs import LatestJob, OwnThread
from ..ranges import slider_range
from ..state import DashboardState
from ..described import campaign_description
from ..style import (CLASS_COLORS, CLASS_MARKERS, MARKER_SYMBOLS, TEXT_STYLE, VERDICT_COLORS, VERDICT_MARKERS,
                     explained)
from ..widgets import HTML, Markdown, WholeNumberInput, description_pane, in_words, whole_number
from ftc_core import FAULT_CLASSES, NO_FAULT, VERDICTS, Scenario
from ftc_core.campaign import CATEGORIES, Campaign, CampaignResult, local_pool

# the Bokeh backend of the map's HoloViews elements: holoviews.util.extension loads it and makes it current, without
# the notebook's hv.extension, which, imported in a notebook, would load BokehJS once more (from a CDN: offline, no plot)
hv.util.extension("bokeh")

CAMPAIGN_BUDGET = 500
"""Most cases of one campaign on the page: 500 cases take 0.5-3 min on two cores, so one session
cannot hold the shared pool for long; larger campaigns belong in ``python -m ftc_core.campaign``."""
POOL_WORKERS = 2
"""Worker processes shared by every session of the server."""
DEFAULT_POINTS, MAX_POINTS, MAX_SEEDS = 11, 25, 5
AXES = ("fa1", "fa2", "ta1", "ta2", "loss1", "loss2", "F1_target", "F2_target", "Tf", "Tf_max", "S1", "S2",
        "eps1", "eps2", "T_win", "noise", "K1", "K2", "K3")
"""The parameters a campaign on the page may vary (not the sampling or the length of a run: the budget)."""
COLOR_BY = {"verdict": "verdict", "online class": "fault_class", "offline class": "offline_class"}
COLORS = {**CLASS_COLORS, **VERDICT_COLORS}
MARKERS = {**CLASS_MARKERS, NO_FAULT: "hex", **VERDICT_MARKERS}
"""Each cell's category as a shape too (colour is never the only carrier); "no fault" apart from
accommodable, which the maps of the online class show side by side."""
MARK = "#111111"

_pool: ProcessPoolExecutor | None = None
_pool_lock = threading.Lock()


def campaign_pool() -> ProcessPoolExecutor:
    """The server's worker processes for campaigns, started on first use and kept warm."""
    global _pool
    with _pool_lock:
        if _pool is None:
            _pool = local_pool(POOL_WORKERS)
        return _pool


def label(name: str) -> str:
    """The page's label of a scenario parameter."""
    return Scenario.param[name].label or name


def crossed(column: str) -> bool:
    """Whether the map coloured by ``column`` crosses the cells where the online and static classes
    differ (a map of verdicts does not)."""
    return column != "verdict"


def legend_html(categories, crosses: bool) -> str:
    """A row of keys naming ``categories``, each with its colour and the shape the map draws on its cells
    (:data:`MARKERS`), and the crosses' meaning where the map draws them (``crosses``)."""
    keys = "".join(f'<span class="ftc-campaign-key" data-category="{c}" data-marker="{MARKERS[c]}">'
                   f'<span style="display:inline-block;width:14px;height:14px;background:{COLORS[c]};'
                   f'border:1px solid #333;margin:0 4px 0 12px;vertical-align:middle"></span>'
                   f'{MARKER_SYMBOLS[MARKERS[c]]} {c}</span>' for c in categories)
    cross = ('<span class="ftc-campaign-crosses" style="margin-left:12px">✕ online ≠ static class</span>'
             if crosses else "")
    return f'<div class="ftc-campaign-legend">{keys}{cross}</div>'


def crossed_cells(result: CampaignResult | None, column: str) -> np.ndarray:
    """``(n, 2)`` the ``(x, y)`` of the cells the map coloured by ``column`` crosses: where the online
    class differs from the static one, on a map coloured by a class (none on a map of verdicts)."""
    if result is None or not crossed(column):
        return np.empty((0, 2))
    kx, ky = result.varied
    cells = result.map(column, kx, ky)
    rows, cols = np.nonzero(result.disagreement(kx, ky))
    return np.column_stack([cells.x_values[cols], cells.y_values[rows]]) if len(rows) else np.empty((0, 2))


SHAPED = tuple(dict.fromkeys(c for column in COLOR_BY.values() for c in CATEGORIES[column]))
"""Every category a map may show: one layer of shapes each, drawn empty when the map shows none (a
DynamicMap keeps the layers of its first frame; one layer per marker, as BokehJS drew a marker column
of a tapped glyph shifted by the selection)."""


def cell_shapes(result: CampaignResult | None, column: str) -> dict[str, np.ndarray]:
    """Per category of :data:`SHAPED`, ``(n, 2)`` the ``(x, y)`` of the cells of the map coloured by
    ``column`` whose most frequent category it is (drawn with its shape, :data:`MARKERS`); empty for
    the others."""
    out = {c: np.empty((0, 2)) for c in SHAPED}
    if result is None:
        return out
    kx, ky = result.varied
    cells = result.map(column, kx, ky)
    X, Y = np.meshgrid(cells.x_values, cells.y_values)
    for k, c in enumerate(cells.categories):
        out[c] = np.column_stack([X[cells.codes == k], Y[cells.codes == k]])
    return out


def _name_map(plot, element) -> None:
    """Name the map's figure and data source (for tests); show each cell's category by name in the hover."""
    names = element.vdims[0].values or []
    plot.handles["source"].name = "campaign_cells"
    plot.state.name = "campaign_map"
    hover = plot.handles.get("hover")
    if hover is not None:
        kx, ky = (d.name for d in element.kdims)
        hover.tooltips = [(kx, "$x{0.000}"), (ky, "$y{0.000}"), ("most frequent", "@image{name}"),
                          ("of the cell's cases", "@share{0} %"), ("cases", "@cases")]
        hover.formatters = {"@image": CustomJSHover(code=f"const n = {json.dumps(list(names))};"
                                                         "return value >= 0 ? n[value] : 'none';")}


CONFUSION_CMAP = process_cmap("Blues", 256)     # light (no run) to dark (most runs)


def count_ink(count: float, top: float) -> str:
    """Text colour of a count on its confusion-matrix cell (coloured ``count / top`` along
    :data:`CONFUSION_CMAP`): white on dark cells, black on light ones, by the cell's relative luminance."""
    hex_ = CONFUSION_CMAP[min(255, int(round(255 * count / top))) if top > 0 else 0].lstrip("#")
    rgb = [int(hex_[k:k + 2], 16) / 255 for k in (0, 2, 4)]
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb]
    luminance = 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]
    return "white" if luminance < 0.18 else "black"     # the contrast of both inks is equal near 0.18


def _name_source(name: str, plot, element) -> None:
    plot.handles["source"].name = name


def _name_confusion(plot, element) -> None:
    plot.handles["source"].name = "campaign_confusion"


def _name_labels(ink: str, plot, element) -> None:
    plot.handles["source"].name = f"campaign_counts_{ink}"


class CampaignView(pn.viewable.Viewer):
    """Vary two parameters around the current scenario; map the verdict or class; load a cell's case."""

    state = param.ClassSelector(class_=DashboardState)
    result = param.ClassSelector(class_=CampaignResult, default=None, allow_None=True, constant=True,
                                 doc="The shown campaign's result (partial if cancelled).")
    color_by = param.Selector(objects=list(COLOR_BY), default="verdict", label="Colour the map by")
    running = param.Boolean(False, constant=True, doc="A campaign of this session is running.")

    explanation = ("**Campaign.** Do the classes hold in the closed loop? Every cell is a run of the current "
                   "scenario with the two parameters set to the cell's values (and a noise seed): its verdict, "
                   "its class found online, or the class predicted offline (the fault known from the start), "
                   "each with its colour and shape. Coloured by a class, ✕ marks cells whose online class "
                   "differs from the static one. The matrix counts the runs "
                   "per predicted class and verdict. Click a cell to load its case.")

    def __init__(self, **params):
        super().__init__(**params)
        options = {label(n): n for n in AXES}
        self.x = pn.widgets.Select(label="Vary along x", options=options, value="fa1", sizing_mode="stretch_width")
        self.y = pn.widgets.Select(label="Vary along y", options=options, value="fa2", sizing_mode="stretch_width")
        self.x_span = pn.widgets.RangeSlider(label="x from, to", sizing_mode="stretch_width")   # not the label:
        self.y_span = pn.widgets.RangeSlider(label="y from, to", sizing_mode="stretch_width")   # one slider each
        self.points = WholeNumberInput(label="Points per axis", value=DEFAULT_POINTS, step=1,
                                       sizing_mode="stretch_width", css_classes=["ftc-campaign-points"])
        self.seeds = WholeNumberInput(label="Noise seeds per cell", value=1, step=1,
                                      sizing_mode="stretch_width", css_classes=["ftc-campaign-seeds"])
        self._counts = {self.points: (2, MAX_POINTS, DEFAULT_POINTS), self.seeds: (1, MAX_SEEDS, 1)}   # lo, hi, held
        self.run_button = pn.widgets.Button(label="Run campaign", color="primary", sizing_mode="stretch_width")
        self.cancel_button = pn.widgets.Button(label="Cancel", color="light", disabled=True,
                                               sizing_mode="stretch_width")
        self.progress = pn.indicators.Progress(value=0, max=1, visible=False, sizing_mode="stretch_width",
                                               css_classes=["ftc-campaign-progress"])
        self.info = Markdown("", styles=TEXT_STYLE, sizing_mode="stretch_width", css_classes=["ftc-campaign-info"])
        self.legend = HTML("", sizing_mode="stretch_width")
        self.description = description_pane()
        self.run_button.on_click(lambda _event: self.start())
        self.cancel_button.on_click(lambda _event: self.cancel())
        self.x.param.watch(lambda _e: self._reset_span(self.x, self.x_span), "value")
        self.y.param.watch(lambda _e: self._reset_span(self.y, self.y_span), "value")
        for w in (self.points, self.seeds):
            w.param.watch(lambda e: self._count_entered(e.obj, e.new), "value")
        self._reset_span(self.x, self.x_span)
        self._reset_span(self.y, self.y_span)
        self._stop = threading.Event()
        # its driving thread mostly waits on the processes: a thread of its own, not a compute thread
        self._jobs = LatestJob(pn.state.curdoc if self.state.background else None, OwnThread("ftc-campaign"))
        if self.state.background:                # a closed page stops its campaign
            pn.state.on_session_destroyed(lambda _context: self._stop.set())
        self._tap = hv.streams.Tap()             # a stream of the map itself, so the page's copy of the map keeps it
        self._tap.add_subscriber(lambda x, y: self.load_cell(x, y))     # every click, the same cell again too
        dmap = hv.DynamicMap(self._map_element, streams=[self._tap])
        controls = pn.Column(pn.Row(self.x, self.y), pn.Row(self.x_span, self.y_span), pn.Row(self.points, self.seeds),
                             pn.Row(self.run_button, self.cancel_button), self.progress, self.info,
                             sizing_mode="stretch_width")
        plots = pn.FlexBox(pn.Column(pn.widgets.RadioButtonGroup.from_param(self.param.color_by), self.legend,
                                     pn.pane.HoloViews(dmap, sizing_mode="stretch_width"),
                                     sizing_mode="stretch_width", styles={"flex": "2 1 420px"}),
                           pn.Column(pn.pane.HoloViews(hv.DynamicMap(self._confusion_element),
                                                       sizing_mode="stretch_width"),
                                     sizing_mode="stretch_width", styles={"flex": "1 1 320px"}),
                           sizing_mode="stretch_width")
        self._layout = explained(pn.pane.Markdown("### Campaign"), controls, plots, self.description,
                                 text=self.explanation)
        self._check_budget()
        self._show_legend()

    # -- the campaign ------------------------------------------------------------
    def campaign(self) -> Campaign:
        """The campaign the widgets describe, around the current scenario."""
        points, seeds = (self._counts[w][2] for w in (self.points, self.seeds))
        vary = {w.value: np.linspace(*span.value, points) for w, span in
                ((self.x, self.x_span), (self.y, self.y_span))}
        if self.x.value == self.y.value:
            raise ValueError("choose two different parameters")
        return Campaign(self.state.scenario.copy(), vary=vary, seeds=range(seeds))

    def start(self) -> None:
        """Run the campaign the widgets describe: in the background on a server, else here and now."""
        try:
            campaign = self.campaign()
        except ValueError as exc:
            self.info.object = f"Not run: {exc}."
            return
        if len(campaign) > CAMPAIGN_BUDGET:
            self.info.object = f"Not run: {len(campaign)} cases exceed the page's budget of {CAMPAIGN_BUDGET}."
            return
        self._stop = threading.Event()
        self._set_running(True)
        self.progress.param.update(value=0, max=len(campaign), visible=True)
        self.info.object = f"Running {len(campaign)} cases ({campaign.varied[0]} × {campaign.varied[1]} × " \
                           f"{len(campaign.design.seeds)} seeds)…"
        send = self._jobs.send
        self._jobs.request(lambda: partial(self._finished, *self._run(
            campaign, lambda done, total: send(partial(self._progress, done, total)))))

    def _run(self, campaign: Campaign, progress) -> tuple[CampaignResult | None, Exception | None]:
        try:
            return campaign.run(client=campaign_pool(), progress=progress, cancel=self._stop,
                                workers=POOL_WORKERS), None
        except Exception as exc:                      # shown in the page; a campaign never kills the session
            return None, exc

    def cancel(self) -> None:
        """Stop the running campaign after the chunks in progress; its finished cases are shown."""
        self._stop.set()
        self.cancel_button.disabled = True

    def _progress(self, done: int, total: int) -> None:
        self.progress.value = done
        self.info.object = f"{done} of {total} cases done…"

    def _finished(self, result: CampaignResult | None, exc: Exception | None) -> None:
        self._set_running(False)
        self.progress.visible = False
        if exc is not None:
            self.info.object = f"The campaign failed ({type(exc).__name__}: {exc})."
            return
        with param.edit_constant(self):
            self.result = result
        done = f"{len(result.table)} of {result.n_cases} cases" if result.cancelled else f"{result.n_cases} cases"
        self.info.object = (f"{'Cancelled after' if result.cancelled else 'Done:'} {done} in {result.elapsed:.1f} s "
                            f"({result.cases_per_second:.1f} cases/s). Click a cell to load its case.")

    def _set_running(self, running: bool) -> None:
        with param.edit_constant(self):
            self.running = running
        self.cancel_button.disabled = not running
        self._check_budget()

    def _count_entered(self, box: WholeNumberInput, value) -> None:
        """A number typed in the points or seeds box: held if it is a whole number in the box's range,
        else refused with the reason, and the box shows the number held again."""
        lo, hi, held = self._counts[box]
        try:
            n = whole_number(value, box.label, lo, hi)
        except ValueError as exc:
            if value != held:
                box.value = held                       # comes back here, with the number held
                self.info.object = f"{exc}; back to {held}."
            return
        self._counts[box] = (lo, hi, n)
        self._check_budget()

    def _check_budget(self) -> None:
        points, seeds = (self._counts[w][2] for w in (self.points, self.seeds))
        n = points ** 2 * seeds
        over = n > CAMPAIGN_BUDGET
        self.run_button.disabled = self.running or over
        if over:
            self.info.object = f"{n} cases exceed the page's budget of {CAMPAIGN_BUDGET}: fewer points or seeds."
        elif not self.running and self.result is None:
            self.info.object = f"{n} cases around the current scenario."

    def _reset_span(self, select: pn.widgets.Select, span: pn.widgets.RangeSlider) -> None:
        """The span of ``select``'s parameter: the range its slider offers now."""
        p = Scenario.param[select.value]
        lo, hi = slider_range(self.state.scenario.values(), select.value)
        span.param.update(start=lo, end=hi, value=(lo, hi), step=p.step or 0.01)

    # -- exploring the result -------------------------------------------------------
    def load_cell(self, x: float | None, y: float | None) -> bool:
        """Load the case of the cell nearest to ``(x, y)`` (its first seed) into the live simulation."""
        result = self.result
        if result is None or x is None or y is None:
            return False
        kx, ky = result.varied
        cells = result.map(COLOR_BY[self.color_by], kx, ky)
        vx = cells.x_values[int(np.argmin(np.abs(cells.x_values - x)))]
        vy = cells.y_values[int(np.argmin(np.abs(cells.y_values - y)))]
        values = {kx: float(vx), ky: float(vy), "seed": int(result.design.seeds[0])}
        loaded = self.state.update(**values)
        self.info.object = (f"Loaded the case {label(kx)} = {vx:.3g}, {label(ky)} = {vy:.3g}, seed {values['seed']}."
                            if loaded else f"Not loaded: {self.state.message}")
        return loaded

    @param.depends("color_by", "result", watch=True)
    def _show_legend(self) -> None:
        """The legend of what the map draws (the crosses named only where there are some), and the map
        and matrix in words."""
        column = COLOR_BY[self.color_by]
        self.legend.object = legend_html(CATEGORIES[column], crosses=len(crossed_cells(self.result, column)) > 0)
        labels = {} if self.result is None else {k: label(k) for k in self.result.varied}
        self.description.object = in_words(campaign_description(self.result, column, self.color_by, labels,
                                                                crosses=crossed(column)))

    @param.depends("result", "color_by")
    def _map_element(self, x=None, y=None) -> hv.Overlay:
        """The map (``x, y``: the click, which :meth:`load_cell` handles; a click does not change the map)."""
        column = COLOR_BY[self.color_by]
        categories = CATEGORIES[column]
        result = self.result
        if result is None:
            kx, ky = self.x.value, self.y.value
            codes, share, cases = np.full((2, 2), -1.0), np.zeros((2, 2)), np.zeros((2, 2))
            xs, ys = np.array(self.x_span.value), np.array(self.y_span.value)
        else:
            kx, ky = result.varied
            cells = result.map(column, kx, ky)
            xs, ys = cells.x_values, cells.y_values
            total = cells.counts.sum(axis=2)
            codes = cells.codes.astype(float)                  # -1: no case (drawn transparent)
            share = 100 * cells.counts.max(axis=2) / np.maximum(total, 1)
            cases = total.astype(float)
        kdims = [hv.Dimension(kx, label=label(kx)), hv.Dimension(ky, label=label(ky))]
        image = hv.Image((xs, ys, codes, share, cases), kdims=kdims,
                         vdims=[hv.Dimension("code", values=list(categories)), "share", "cases"])
        image = image.opts(cmap=[COLORS[c] for c in categories], clim=(-0.5, len(categories) - 0.5),
                           tools=["hover", "tap"], responsive=True, height=440, colorbar=False,
                           hooks=[_name_map], title=f"{self.color_by} over {label(kx)} × {label(ky)}",
                           framewise=True, clipping_colors={"min": "#ffffff00"})
        kept = dict(nonselection_alpha=1.0, selection_alpha=1.0)          # a click selects no shape
        overlay = image
        for c, points in cell_shapes(result, column).items():
            overlay = overlay * hv.Points(points, kdims=kdims).opts(
                marker=MARKERS[c], size=10, fill_color="white", fill_alpha=0.9, line_color=MARK, line_width=1.3,
                tools=[], hooks=[partial(_name_source, f"campaign_shapes_{c.replace(' ', '_')}")], **kept)
        crosses = hv.Points(crossed_cells(result, column), kdims=kdims).opts(
            marker="x", size=14, color=MARK, line_width=2, tools=[], hooks=[partial(_name_source, "campaign_crosses")],
            **kept)
        return overlay * crosses

    @param.depends("result")
    def _confusion_element(self) -> hv.Overlay:
        table = None if self.result is None else self.result.confusion("offline_class")
        rows = [(v, c, 0 if table is None else int(table.loc[c, v])) for c in FAULT_CLASSES for v in VERDICTS]
        kdims = [hv.Dimension("verdict", values=list(VERDICTS)), hv.Dimension("offline class", values=list(FAULT_CLASSES))]
        top = max(1, max(n for *_, n in rows))
        heat = hv.HeatMap(rows, kdims=kdims, vdims=["runs"]).opts(
            cmap=CONFUSION_CMAP, clim=(0, top), responsive=True, height=440, colorbar=False, tools=["hover"],
            hooks=[_name_confusion], title="runs: predicted class × verdict", xrotation=0, framewise=True)
        overlay = heat
        for ink in ("black", "white"):                # each count readable on its cell
            mine = [r for r in rows if count_ink(r[2], top) == ink]
            overlay = overlay * hv.Labels(mine, kdims=kdims, vdims=["runs"]).opts(
                text_font_size="14pt", text_color=ink, hooks=[partial(_name_labels, ink)])
        return overlay

    def __panel__(self):
        return self._layout
