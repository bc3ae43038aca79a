"""Time-series views: outputs, inputs, faults, and the replanning comparison (paper, Figs. 1-3, 6, 7).

All share one time range (zoom one, zoom all). Each owns one named
``ColumnDataSource`` whose ``data`` is replaced in place on every result,
decimated by :func:`app.downsample.minmax_decimate`.
"""
from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numpy as np
import panel as pn
import param
from bokeh.core.property.vectorization import value
from bokeh.models import ColumnDataSource, Label, LegendItem, Line, Range1d, Span

from ..downsample import minmax_decimate
from ..shared import DERIVED
from ..compute import Result
from ..pin import pin_name, pinned_words
from ..state import DashboardState
from ..style import (ACTUATOR_COLORS, ESTIMATE_COLORS, NEUTRAL, add_hover, explained, legend_glyph,
                       make_figure, style_legend, update_range)
from ..widgets import description_pane, in_words
from ..words import (HIDDEN_WORDS, comparison_words, faults_description, inputs_description, inputs_scale,
                     off_scale_label, outputs_description)
from .sources import own_columns, replace_data, set_changed

DIVERGED_COLOR = "#a50026"
PIN_WIDTH, PIN_DASH, PIN_ALPHA = 3.5, [14, 7], 0.5     # a pinned run: thick, long dashes, behind the run shown


def padded(a: np.ndarray, n: int) -> np.ndarray:
    """``a`` extended with NaN to length ``n`` (a run cut at divergence)."""
    out = np.full(n, np.nan)
    out[: len(a)] = a
    return out


def beside_line(label, at: float | None, T_end: float) -> None:
    """Put ``label`` right of its vertical line at ``at``, or left of it when the line is late in the run,
    so that it is never cut at the plot's edge."""
    align, offset = ("right", -4) if at is not None and at > 0.7 * T_end else ("left", 4)
    set_changed(label, text_align=align, x_offset=offset)


class TimeSeriesView(pn.viewable.Viewer):
    """A figure over time fed from one named source; subclasses say what to plot."""

    state = param.ClassSelector(class_=DashboardState)
    x_range = param.ClassSelector(class_=Range1d, doc="Time range shared by all time-series views.")

    name_prefix = ""             # model names: f"{name_prefix}_fig", f"{name_prefix}_source"
    given: tuple[str, ...] = ()  # the series that are the question, not the run: drawn while the class votes on it
    title = ""
    y_label = ""
    explanation = ""
    describe: Callable[[Result], str] | None = None   # the plot in words (its text alternative), from the run
    pinnable: tuple[str, ...] = ()  # the series of a pinned run drawn beside the run shown (dashed), one per actuator

    def __init__(self, **params):
        super().__init__(**params)
        self.source = ColumnDataSource(data={k: np.array([]) for k in ["t", *self.columns()]},
                                       name=f"{self.name_prefix}_source")
        self.figure = make_figure(f"{self.name_prefix}_fig", self.title, "time t [s]", self.y_label,
                                  x_range=self.x_range, y_range=Range1d(-1, 1))
        self.draw(self.figure)
        # where a run diverged: its record stops there (marked in every time-series view)
        self.diverged = Span(dimension="height", line_color=DIVERGED_COLOR, line_width=3, location=0,
                             visible=False, name=f"{self.name_prefix}_diverged")
        self.diverged_label = Label(x=0, y=48, y_units="screen", text="", x_offset=-4, text_align="right",
                                    text_font_size="12pt", text_font_style="bold", text_color=DIVERGED_COLOR,
                                    background_fill_color="white", background_fill_alpha=0.85, visible=False,
                                    name=f"{self.name_prefix}_diverged_label")
        self.figure.add_layout(self.diverged)
        self.figure.add_layout(self.diverged_label)
        style_legend(self.figure, place="below", ncols=3)
        self._pane = pn.pane.Bokeh(self.figure, sizing_mode="stretch_width")
        self.description = description_pane(visible=self.describe is not None)
        self._layout = explained(self._pane, self.description, text=self.explanation)
        self.caption = self._layout[-1]
        self._drawn = None                   # the run whose series the source holds
        self._shown: dict[str, np.ndarray] = {}      # the decimated series drawn (see annotate)
        self.pin_source: ColumnDataSource | None = None   # the pinned run's curves, made when a run is first pinned
        self.pin_renderers: list = []
        self.pin_item: LegendItem | None = None
        self._pin_shown: dict[str, np.ndarray] = {}  # the pinned run's decimated series drawn
        if self.state.result is not None:
            self.refresh()

    def columns(self) -> list[str]:
        """Names of the plotted series (besides ``t``)."""
        raise NotImplementedError

    def draw(self, p) -> None:
        """Add glyphs, annotations and hover to ``p``."""
        raise NotImplementedError

    def series(self, result: Result) -> dict[str, np.ndarray]:
        """Full-resolution series of ``result`` for :meth:`columns`."""
        raise NotImplementedError

    def annotate(self, result: Result, shown: dict[str, np.ndarray]) -> None:
        """Update annotations and ranges after the data (optional); ``shown``: the decimated
        :meth:`series` drawn (empty unless :meth:`shows`), which keep each curve's extremes."""

    def shows(self, result: Result) -> bool:
        """Whether the view has data for ``result`` (else it stays empty)."""
        return True

    @param.depends("state.updating_run", watch=True)
    def _busy(self) -> None:
        self._layout.loading = self.state.updating_run

    @property
    def run_hidden(self) -> bool:
        """Whether the class votes on what the run will do: only the :attr:`given` series are drawn."""
        return self.state.hidden == "run"

    @param.depends("state.hidden", watch=True)
    def _hide(self) -> None:
        if self.state.result is not None:
            self._drawn = None
            self.refresh()

    @param.depends("state.result", watch=True)
    def refresh(self) -> None:
        """Replace the source's data from the current result, in place (not again when only the
        result's second phase, the regions, is new: its run is the one drawn); while the class votes
        on the run, the series not :attr:`given` are empty (NaN)."""
        result = self.state.result
        if result.sim is self._drawn:
            return
        self._drawn = result.sim
        cols = {}
        if self.shows(result):
            # the same on every page showing this run: computed once (app.shared.DERIVED), copied into this
            # page's source (a source's columns are patched in place)
            cols, sent = DERIVED.get(result.sim, (self.name_prefix, self.run_hidden, result.replanned),
                                     partial(self._decimated, result))
            replace_data(self.source, own_columns(sent))
        elif len(self.source.data["t"]):
            self.source.data = {k: np.array([], dtype=np.float32) for k in self.source.data}
        at = result.sim.diverged_at if self.shows(result) and not self.run_hidden else None
        set_changed(self.diverged, visible=at is not None)
        set_changed(self.diverged_label, visible=at is not None)
        if at is not None:
            set_changed(self.diverged, location=float(at))
            set_changed(self.diverged_label, x=float(at), text=f"diverged at {at:.2f} s")
            beside_line(self.diverged_label, at, float(result.values["T_end"]))
        self._shown = cols
        self._describe()
        self.annotate(result, cols)

    def _decimated(self, result: Result) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """The decimated :meth:`series` of ``result`` (those not :attr:`given` NaN while the class votes
        on the run), and the source's columns of them: ``t`` and the series in float32."""
        series = self.series(result)
        if self.run_hidden:
            series = {k: v if k in self.given else np.full(len(v), np.nan) for k, v in series.items()}
        t, cols = minmax_decimate(result.sim.t, series)
        # float32 halves what goes over the websocket; plenty for pixels and tooltips
        return cols, {k: np.asarray(v, dtype=np.float32) for k, v in {"t": t, **cols}.items()}

    def _describe(self) -> None:
        """The plot in words: the run shown, then the pinned run drawn beside it (if any)."""
        result = self.state.result
        if self.describe is None or result is None:
            return
        if self.run_hidden:
            text = HIDDEN_WORDS["run"].capitalize()
        else:
            # the same on every page showing this run: made once (app.shared.DERIVED)
            text = DERIVED.get(result, (self.name_prefix, "words"), partial(self.describe, result))
            if self._pin_shown:
                text += " " + pinned_words(self.state.pinned, result, self.describe)
        self.description.object = in_words(text)

    @param.depends("state.pinned", "state.hidden", watch=True)
    def _show_pinned(self) -> None:
        """Draw the pinned run's :attr:`pinnable` series, dashed, and name it in the legend; none while
        the class votes on the run (the pinned run may be the one voted on)."""
        pinned = self.state.pinned
        if not self.pinnable or (pinned is None and self.pin_source is None):
            return
        if self.pin_source is None:
            self._add_pinned()
        drawn = pinned is not None and not self.run_hidden
        cols = {}
        if drawn:
            series = self.series(pinned)
            t, cols = minmax_decimate(pinned.sim.t, {k: series[k] for k in self.pinnable})
            replace_data(self.pin_source, {k: np.asarray(v, dtype=np.float32) for k, v in {"t": t, **cols}.items()})
        elif len(self.pin_source.data["t"]):
            self.pin_source.data = {k: np.array([], dtype=np.float32) for k in self.pin_source.data}
        self._pin_shown = cols
        for r in self.pin_renderers:
            set_changed(r, visible=drawn)
        set_changed(self.pin_item, visible=drawn)
        if drawn:
            set_changed(self.pin_item, label=value(pin_name(pinned.values)))
        if self.state.result is not None:
            self._describe()
            self.annotate(self.state.result, self._shown)

    def _add_pinned(self) -> None:
        """The pinned run's source, dashed curves and legend entry (added when a run is first pinned: a
        page where none is pinned holds none of them)."""
        self.pin_source = ColumnDataSource(data={k: np.array([], dtype=np.float32) for k in ["t", *self.pinnable]},
                                           name=f"{self.name_prefix}_pinned")
        self.pin_renderers = [self.figure.add_glyph(self.pin_source, Line(
            x="t", y=k, line_color=c, line_width=PIN_WIDTH, line_dash=PIN_DASH, line_alpha=PIN_ALPHA))
            for k, c in zip(self.pinnable, ACTUATOR_COLORS)]
        self.pin_item = LegendItem(label=value("pinned"), renderers=self.pin_renderers, visible=False)
        self.figure.legend[0].items.append(self.pin_item)

    def __panel__(self):
        return self._layout


def _line(p, source, y, color, label, width=2.0, dash="solid", alpha=1.0):
    return legend_glyph(p, source, Line(x="t", y=y, line_color=color, line_width=width, line_dash=dash,
                                        line_alpha=alpha), label)


def _limit_lines(p, name: str) -> ColumnDataSource:
    """Dotted saturation limits ``+-S1``, ``+-S2`` on ``p``; returns their (named) data source."""
    limits = ColumnDataSource(data={"t": [0.0, 1.0], "hi1": [1.0, 1.0], "lo1": [-1.0, -1.0],
                                    "hi2": [1.0, 1.0], "lo2": [-1.0, -1.0]}, name=name)
    for i, c in zip((1, 2), ACTUATOR_COLORS):
        for side in ("hi", "lo"):
            _line(p, limits, f"{side}{i}", c, f"±S{i}", width=2, dash="dotted")
    return limits


def _show_limits(limits: ColumnDataSource, figure, v: dict, *curves: np.ndarray) -> None:
    """Move the limit lines to the run's ``S1``, ``S2`` and ``T_end``; fit the y range to them and
    to every plotted curve in ``curves`` (none is cut out of view)."""
    T = float(v["T_end"])
    replace_data(limits, {"t": [0.0, T], "hi1": [v["S1"]] * 2, "lo1": [-v["S1"]] * 2,   # listed in the legend
                          "hi2": [v["S2"]] * 2, "lo2": [-v["S2"]] * 2})
    S = max(v["S1"], v["S2"])
    lo, hi = _finite_bounds(*curves, [-1.4 * S, 1.4 * S])
    pad = 0.08 * (hi - lo)
    update_range(figure.y_range, lo - pad, hi + pad, shrink=0.9)


def _finite_bounds(*arrays) -> tuple[float, float]:
    stacked = np.concatenate([np.ravel(a) for a in arrays])
    stacked = stacked[np.isfinite(stacked)]
    if stacked.size == 0:
        return -1.0, 1.0
    return float(stacked.min()), float(stacked.max())


class OutputsView(TimeSeriesView):
    """Flat outputs ``F1, F2`` and their references (Figs. 3 and 6)."""

    name_prefix = "outputs"
    given = ("F1_ref", "F2_ref")
    title = "Outputs F and references F*"
    y_label = "F1 = x1, F2 = x3 [rad/s]"
    describe = staticmethod(outputs_description)
    pinnable = ("F1", "F2")
    explanation = ("**Outputs.** Thick lines: the angular velocities *F1*, *F2*. Thin solid: the "
                   "reference they follow; dashed: the original reference, shown once replanning "
                   "has changed it. Vertical lines: replanning instant *t_r* and planned arrival. Long "
                   "dashes: a run kept for comparison (*Pin this run*).")

    def columns(self):
        return ["F1", "F2", "F1_ref", "F2_ref", "F1_orig", "F2_orig"]

    def draw(self, p):
        s = self.source
        outs = [_line(p, s, f"F{i}", c, f"F{i}", width=4, alpha=0.55)
                for i, c in zip((1, 2), ACTUATOR_COLORS)]
        for i, c in zip((1, 2), ACTUATOR_COLORS):
            _line(p, s, f"F{i}_ref", c, f"F{i}* followed", width=1.6)
        self.original = [_line(p, s, f"F{i}_orig", c, f"F{i}* original", width=1.6, dash="dashed")
                         for i, c in zip((1, 2), ACTUATOR_COLORS)]
        add_hover(p, outs[:1], [("t", "@t{0.00} s"), ("F1", "@F1{0.000}"), ("F1*", "@F1_ref{0.000}"),
                                ("F2", "@F2{0.000}"), ("F2*", "@F2_ref{0.000}")])
        self.t_r = Span(dimension="height", line_color=NEUTRAL, line_dash="dotdash", line_width=2,
                        location=0, visible=False, name="outputs_t_r")
        self.arrival = Span(dimension="height", line_color=NEUTRAL, line_dash="dashed", line_width=2,
                            location=0, visible=False, name="outputs_arrival")
        # t_r and the arrival are labelled at different heights, on white boxes (see annotate)
        # on a white box: the lines running through the plot's foot never strike through them
        box = dict(text_font_size="12pt", text_color="#444444", background_fill_color="white",
                   background_fill_alpha=0.85, visible=False)
        self.t_r_label = Label(x=0, y=28, y_units="screen", text="t_r", x_offset=4, name="outputs_t_r_label", **box)
        self.arrival_label = Label(x=0, y=8, y_units="screen", text="arrival", x_offset=4,
                                   name="outputs_arrival_label", **box)
        for a in (self.t_r, self.arrival, self.t_r_label, self.arrival_label):
            p.add_layout(a)

    def series(self, result):
        sim = result.sim
        orig = sim.reference_original if result.replanned else np.full_like(sim.reference, np.nan)
        ref = sim.reference_original if result.replanned and self.run_hidden else sim.reference   # the plan asked
        return {"F1": sim.x[:, 0], "F2": sim.x[:, 2],
                "F1_ref": ref[:, 0], "F2_ref": ref[:, 1],
                "F1_orig": orig[:, 0], "F2_orig": orig[:, 1]}

    def annotate(self, result, shown):
        sim, c = result.sim, result.classification
        hidden = self.run_hidden                                  # the plan asked for only: no replanning
        for r in self.original:
            set_changed(r, visible=result.replanned and not hidden)
        for item in self.figure.legend[0].items:                  # no legend entry for what is not drawn
            if any(r in self.original for r in item.renderers):
                set_changed(item, visible=result.replanned and not hidden)
        t_r = None if hidden else c.t_r
        set_changed(self.t_r, visible=t_r is not None)
        set_changed(self.t_r_label, visible=t_r is not None)
        arrival = float((sim.ref_original if hidden and result.replanned else sim.ref).arrival)
        if t_r is not None:
            set_changed(self.t_r, location=float(t_r))
            set_changed(self.t_r_label, x=float(t_r))
        # the labels stand at different heights, on boxes over the lines
        for label, at in ((self.t_r_label, t_r), (self.arrival_label, arrival)):
            beside_line(label, at, float(result.values["T_end"]))
        set_changed(self.arrival, location=arrival, visible=True)
        set_changed(self.arrival_label, x=arrival, text=f"arrival {arrival:.1f} s", visible=True)
        lo, hi = _finite_bounds(*(shown[k] for k in ("F1", "F2", "F1_ref", "F2_ref")), *self._pin_shown.values())
        update_range(self.figure.y_range, lo, hi)
        set_changed(self.x_range, start=0.0, end=float(result.values["T_end"]))


class InputsView(TimeSeriesView):
    """Applied and free inputs with the saturation limits (Fig. 2)."""

    name_prefix = "inputs"
    title = "Inputs u (solid), free u' (dashed)"
    y_label = "input"
    describe = staticmethod(inputs_description)
    pinnable = ("u1", "u2")
    explanation = ("**Inputs.** Solid: what the actuators apply, *sat(u')*; dashed: the free input "
                   "*u'* the controller asks for. Dotted: saturation limits *±S1*, *±S2*. Where a "
                   "dashed line leaves its band, the input is cut and tracking suffers. Long dashes: the "
                   "applied inputs of a run kept for comparison (*Pin this run*).")

    def columns(self):
        return ["u1", "u2", "u1_free", "u2_free"]

    def draw(self, p):
        s = self.source
        applied = [_line(p, s, f"u{i}", c, f"u{i} applied", width=2.5) for i, c in zip((1, 2), ACTUATOR_COLORS)]
        for i, c in zip((1, 2), ACTUATOR_COLORS):
            _line(p, s, f"u{i}_free", c, f"u{i}' free", width=1.5, dash="dashed")
        self.limits = _limit_lines(p, "inputs_limits")
        add_hover(p, applied[:1], [("t", "@t{0.00} s"), ("u1", "@u1{0.000}"), ("u1'", "@u1_free{0.000}"),
                                   ("u2", "@u2{0.000}"), ("u2'", "@u2_free{0.000}")])
        # after a diverged run: the readable scale the plot keeps, and what leaves it (app.words.off_scale)
        self.off_scale = Label(x=0, y=1, x_offset=4, y_offset=-4, text="", text_baseline="top", text_font_size="11pt",
                               text_font_style="bold", text_color=DIVERGED_COLOR, background_fill_color="white",
                               background_fill_alpha=0.85, visible=False, name="inputs_off_scale")
        p.add_layout(self.off_scale)

    def series(self, result):
        sim = result.sim
        return {"u1": sim.u[:, 0], "u2": sim.u[:, 1], "u1_free": sim.u_free[:, 0], "u2_free": sim.u_free[:, 1]}

    def annotate(self, result, shown):
        bound = None if self.run_hidden else inputs_scale(result)
        curves = [*shown.values(), *self._pin_shown.values()]
        curves = curves if bound is None else [np.clip(c, -bound, bound) for c in curves]
        _show_limits(self.limits, self.figure, result.values, *curves)
        set_changed(self.off_scale, visible=bound is not None, text=off_scale_label(result) if bound else "",
                    y=float(self.figure.y_range.end))              # the top left corner: the curves keep to the band there


class FaultsView(TimeSeriesView):
    """True and estimated actuator faults (Fig. 1)."""

    name_prefix = "faults"
    given = ("fa1", "fa2")
    title = "Faults f_a (thick), estimates f̂_a"
    y_label = "fault"
    describe = staticmethod(faults_description)
    explanation = ("**Faults.** Thick: the injected step faults *f_a,1*, *f_a,2*; thin: their "
                   "estimates (10)-(11) from algebraic derivatives, eq. (1). The estimate settles "
                   "about one window *T_win* after the step.")

    def columns(self):
        return ["fa1", "fa2", "fa1_hat", "fa2_hat"]

    def draw(self, p):
        s = self.source
        true = [_line(p, s, f"fa{i}", c, f"f_a,{i} true", width=4, alpha=0.55)
                for i, c in zip((1, 2), ACTUATOR_COLORS)]
        for i, c in zip((1, 2), ESTIMATE_COLORS):
            _line(p, s, f"fa{i}_hat", c, f"f_a,{i} estimated", width=1.5)
        add_hover(p, true[:1], [("t", "@t{0.00} s"), ("f_a,1", "@fa1{0.000}"), ("f̂_a,1", "@fa1_hat{0.000}"),
                                ("f_a,2", "@fa2{0.000}"), ("f̂_a,2", "@fa2_hat{0.000}")])

    def series(self, result):
        sim = result.sim
        return {"fa1": sim.fault[:, 0], "fa2": sim.fault[:, 1],
                "fa1_hat": sim.fault_estimate[:, 0], "fa2_hat": sim.fault_estimate[:, 1]}

    def annotate(self, result, shown):
        true = (shown["fa1"], shown["fa2"])
        clip = 2 * max(abs(a).max() for a in true) + 0.1                 # a transient of the estimate is not zoomed on
        lo, hi = _finite_bounds(*true, *(np.clip(shown[k], -clip, clip) for k in ("fa1_hat", "fa2_hat")), [0.0])
        update_range(self.figure.y_range, lo, hi)


class ComparisonView(TimeSeriesView):
    """Free inputs with and without replanning (Fig. 7)."""

    name_prefix = "compare"
    title = "u': replanned vs. original plan"
    y_label = "free input u'"
    explanation = comparison_words(None)

    def columns(self):
        return ["u1_with", "u2_with", "u1_without", "u2_without"]

    def draw(self, p):
        s = self.source
        with_ = [_line(p, s, f"u{i}_with", c, f"u{i}' replanned", width=2.5) for i, c in zip((1, 2), ACTUATOR_COLORS)]
        for i, c in zip((1, 2), ACTUATOR_COLORS):
            _line(p, s, f"u{i}_without", c, f"u{i}' original plan", width=1.8, dash="dashed")
        self.limits = _limit_lines(p, "compare_limits")
        add_hover(p, with_[:1], [("t", "@t{0.00} s"), ("u1' replanned", "@u1_with{0.000}"),
                                 ("u1' original", "@u1_without{0.000}"), ("u2' replanned", "@u2_with{0.000}"),
                                 ("u2' original", "@u2_without{0.000}")])

    def shows(self, result):
        return result.replanned

    def series(self, result):
        sim, n = result.sim, len(result.sim.t)
        base = result.unadapted
        return {"u1_with": sim.u_free[:, 0], "u2_with": sim.u_free[:, 1],
                "u1_without": padded(base.u_free[:, 0], n), "u2_without": padded(base.u_free[:, 1], n)}

    def annotate(self, result, shown):
        _show_limits(self.limits, self.figure, result.values, *shown.values())
        self.caption.object = comparison_words(result)
        waiting = "Press \u201cApply replanning\u201d to compare"
        set_changed(self.figure.title, text=self.title if result.replanned else waiting)
