"""Reachable regions in the plane of targets (paper, Figs. 4, 5); a click moves the target."""
from __future__ import annotations

import contourpy
import numpy as np
import panel as pn
import param
from bokeh.events import DoubleTap, Tap
from bokeh.models import (Arrow, ColumnDataSource, Label, LabelSet, LinearColorMapper, Range1d, Scatter, Title,
                          VeeHead)
from bokeh.palettes import Blues256

from ..compute import RegionMap, Result
from ..shared import DERIVED
from ..state import DashboardState
from ..style import (CLASS_COLORS, CLASS_MARKERS, CLASS_NAMES, HIDDEN, INFEASIBLE, NEUTRAL, OFF_COLOR, add_hover,
                     explained, legend_glyph, make_figure, style_legend)
from ..widgets import description_pane, in_words
from ..words import regions_description
from .sources import own_columns, replace_data, set_changed

# T_f ... T_f,max: hues apart from the class colours, visible on light and dark backgrounds
LEVEL_PALETTE = ("#2c7fb8", "#7b61ff", "#b15fc9", "#e377c2")
BACKGROUND = Blues256[40:230]                                      # T_min shading, short = dark
MOVE_COLOR = "#CC79A7"                                             # arrow to the proposed target
COORD_DECIMALS = 4       # of a contour's points [rad/s]: 1e-4 of a plane about 2 rad/s wide, below a pixel
LABEL_WIDTH = 0.1        # share of the plot's width that a contour label "12.5 s" takes at 1024 px, right of its point
SHORT_NAMES = dict(zip(CLASS_NAMES, ("accommodable", "dyn. severe", "severe")))   # legend: fits 2 columns
FAMILY_WORDS = {"bezier": "Bézier transfer (9)", "quintic": "C2 quintic transfer"}   # Scenario.family


def regions_explanation(family: str) -> str:
    """The regions' caption for transfers of reference family ``family`` (``Scenario.family``)."""
    return ("**Reachable regions** (Fig. 5). Each curve encloses the targets that the "
            f"{FAMILY_WORDS.get(family, family + ' transfer')} reaches in that time without saturating, "
            "with the limits shifted by the *estimated* fault. Grey dashed: the fault-free region at *T_f*. "
            "Shading: minimal transfer time *T_min*. **Click in the plane to move the target.**")


def level_labels(lines: dict[str, list], avoid: list[tuple[float, float]], corner: tuple[float, float],
                 span: tuple[float, float], n_candidates: int = 24) -> dict[str, list]:
    """One in-plot label ``"6 s"`` per level, placed on the level's longest piece where it is
    farthest from the other labels, from the points in ``avoid`` (the start and the target)
    and from the plot's edges (lower left ``corner``, size ``span``).

    Distances are measured in units of the plot's size, so labels keep apart on screen;
    levels are labelled in order, each avoiding the ones before it.
    """
    longest: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for xs, ys, level in zip(lines["xs"], lines["ys"], lines["level"]):
        if len(xs) > len(longest.get(level, ((), ()))[0]):
            longest[level] = (np.asarray(xs), np.asarray(ys))
    placed = [np.array(p, dtype=float) for p in avoid]
    scale = np.array(span, dtype=float)
    lo = np.asarray(corner, dtype=float)
    out = {"x": [], "y": [], "text": []}
    for level, (xs, ys) in longest.items():
        idx = np.unique(np.linspace(0, len(xs) - 1, n_candidates).round().astype(int))
        cands = np.column_stack([xs[idx], ys[idx]])
        rel = (cands - lo) / scale              # a label extends right of its point: keep room for it there
        edge = np.min(np.column_stack([rel[:, 0], 1 - rel[:, 0] - LABEL_WIDTH, rel[:, 1], 1 - rel[:, 1]]), axis=1)
        d = 2.0 * edge                                          # an edge counts double: labels are wide
        if placed:
            d = np.minimum(d, np.min(np.linalg.norm((cands[:, None, :] - np.array(placed)[None]) / scale,
                                                    axis=2), axis=1))
        best = cands[int(np.argmax(d))]
        placed.append(best)
        out["x"].append(float(best[0]))
        out["y"].append(float(best[1]))
        out["text"].append(f"{level:.3g} s")
    return out


def level_lines(F1: np.ndarray, F2: np.ndarray, T_min: np.ndarray, levels) -> dict[str, list]:
    """Boundaries ``T_min = level`` as multi-line data (one row per piece, its coordinates a list of
    :data:`COORD_DECIMALS`-decimal numbers: Bokeh sends each array as a binary buffer of its own, two
    websocket frames, and a region map has a dozen pieces).

    ``inf`` (unreachable) is replaced by a value above every level, so the
    boundary of the unreachable set is drawn where it meets the region.
    """
    top = 2.0 * max(levels) + 1.0
    Z = np.where(np.isfinite(T_min), np.minimum(T_min, top), top)
    gen = contourpy.contour_generator(F1, F2, Z, line_type="Separate")
    xs, ys, labels, colors, widths, values = [], [], [], [], [], []
    for k, level in enumerate(levels):
        if k == 0:
            label = f"{level:.3g} s (T_f)"
        elif k == len(levels) - 1:
            label = f"{level:.3g} s (T_f,max)"
        else:
            label = f"{level:.3g} s"
        for piece in gen.lines(level):           # as numbers in the message, not one binary buffer each
            xs.append(np.round(piece[:, 0], COORD_DECIMALS).tolist())
            ys.append(np.round(piece[:, 1], COORD_DECIMALS).tolist())
            labels.append(label)
            colors.append(LEVEL_PALETTE[round(k * (len(LEVEL_PALETTE) - 1) / max(len(levels) - 1, 1))])
            widths.append(3.5 if k == 0 else 2.0)
            values.append(float(level))
    return {"xs": xs, "ys": ys, "label": labels, "color": colors, "width": widths, "level": values}


class RegionsView(pn.viewable.Viewer):
    """``T_min`` contours at ``Tf`` up to ``Tf_max`` with the limits shifted by the estimated
    fault; the start, the target in its class colour and marker, the proposed new target."""

    state = param.ClassSelector(class_=DashboardState)

    def __init__(self, **params):
        super().__init__(**params)
        p = make_figure("regions_fig", "Reachable regions from the start point", "target F1(T_f) [rad/s]",
                        "target F2(T_f) [rad/s]", height=470, tools="pan,wheel_zoom,box_zoom,reset,save,tap",
                        x_range=Range1d(0, 1), y_range=Range1d(0, 1))
        self.figure = p
        self.shading = ColumnDataSource(data={"image": [], "x": [], "y": [], "dw": [], "dh": []},
                                        name="regions_shading")
        self.mapper = LinearColorMapper(palette=BACKGROUND, low=0, high=1, nan_color=(0, 0, 0, 0))
        img = p.image("image", x="x", y="y", dw="dw", dh="dh", source=self.shading,
                      color_mapper=self.mapper, alpha=0.35)
        add_hover(p, [img], [("target", "($x{0.00}, $y{0.00})"), ("T_min", "@image{0.0} s")], mode="mouse")
        self.contours = ColumnDataSource(data={"xs": [], "ys": [], "label": [], "color": [], "width": [],
                                               "level": []}, name="regions_contours")
        p.multi_line("xs", "ys", source=self.contours, line_color="color", line_width="width",
                     legend_field="label")
        self.level_text = ColumnDataSource(data={"x": [], "y": [], "text": []}, name="regions_level_labels")
        p.add_layout(LabelSet(x="x", y="y", text="text", source=self.level_text, text_font_size="12pt",
                              text_font_style="bold", text_color="#333333", background_fill_color="white",
                              background_fill_alpha=0.8, x_offset=-14, y_offset=-9))
        self.fault_free = ColumnDataSource(data={"xs": [], "ys": []}, name="regions_fault_free")
        p.multi_line("xs", "ys", source=self.fault_free, line_color=NEUTRAL, line_width=2,
                     line_dash="dashed", legend_label="fault-free, T_f")
        self.start = ColumnDataSource(data={"x": [], "y": []}, name="regions_start")
        p.scatter("x", "y", source=self.start, size=16, marker="square", fill_color="white",
                  line_color="black", line_width=2.5, legend_label="start")
        self.new_target = ColumnDataSource(data={"x": [], "y": []}, name="regions_new_target")
        star = dict(marker="star", fill_color="white", line_color="black", line_width=2.5)
        p.scatter("x", "y", source=self.new_target, size=24, **star)
        self.arrow = Arrow(end=VeeHead(size=16, fill_color=MOVE_COLOR, line_color=MOVE_COLOR),
                           line_color=MOVE_COLOR, line_width=3, visible=False,
                           x_start=0, y_start=0, x_end=0, y_end=0, name="regions_arrow")
        p.add_layout(self.arrow)
        self.target = ColumnDataSource(data={"x": [], "y": [], "color": [], "marker": [], "label": []},
                                       name="regions_target")
        p.scatter("x", "y", source=self.target, size=22, marker="marker", fill_color="color",
                  line_color="black", line_width=2)
        self.target_label = Label(x=0, y=0, text="", text_font_size="12pt", text_font_style="bold",
                                  x_offset=14, y_offset=8, background_fill_color="white",
                                  background_fill_alpha=0.75, name="regions_target_label")
        p.add_layout(self.target_label)
        # legend keys drawn from one point outside the data, so a symbol shows while the data is empty
        kinds = (*CLASS_NAMES, INFEASIBLE)
        nowhere = ColumnDataSource(data={"x": [np.nan], "y": [np.nan]})
        for c in kinds:
            legend_glyph(p, nowhere, Scatter(x="x", y="y", marker=CLASS_MARKERS[c], size=16, fill_color=CLASS_COLORS[c],
                                             line_color="black"), SHORT_NAMES.get(c, c))
        legend_glyph(p, nowhere, Scatter(x="x", y="y", size=18, **star), "new target")
        style_legend(p, place="below", ncols=2)
        self.limits = Title(text="", text_font_size="11pt", text_font_style="normal", name="regions_limits")
        p.add_layout(self.limits, "above")
        # BokehJS counts a click within 300 ms of the one before as a double tap, wherever it lands:
        # it moves the target as well, so that two quick clicks end at the second point
        p.on_event(Tap, self._on_tap)
        p.on_event(DoubleTap, self._on_tap)
        self._free_drawn = None            # the fault-free T_min and level whose contour the source holds
        family = self.state.scenario.family if self.state.result is None else self.state.result.values["family"]
        self.description = description_pane()
        self._layout = explained(pn.pane.Bokeh(p, sizing_mode="stretch_width"), self.description,
                                 text=regions_explanation(family))
        self.caption = self._layout[-1]
        if self.state.result is not None:
            self.refresh()

    @param.depends("state.updating_regions", watch=True)
    def _busy(self) -> None:
        self._layout.loading = self.state.updating_regions

    def _on_tap(self, event: Tap | DoubleTap) -> None:
        self.state.set_target(event.x, event.y)

    @param.depends("state.result", watch=True)
    def refresh(self) -> None:
        """Redraw the region map, the points and the labels of the current result, in place
        (once its second phase has computed the map)."""
        result: Result = self.state.result
        if not result.complete:
            return
        region: RegionMap = result.region
        v = result.values
        F1, F2 = region.F1, region.F2
        p = self.figure
        self.caption.object = regions_explanation(region.family)
        set_changed(p.x_range, start=float(F1[0]), end=float(F1[-1]))
        set_changed(p.y_range, start=float(F2[0]), end=float(F2[-1]))
        top = max(region.levels)
        # the shading, lines and labels are the same on every page showing this map: computed once
        # (app.shared.DERIVED); the shading is only sent (read-only), the sources patched get copies
        shade = DERIVED.get(region, "shade",
                            lambda: np.where(region.T_min <= top, region.T_min, np.nan).astype(np.float32))
        set_changed(self.mapper, low=0.0, high=float(top))
        self.shading.data = {"image": [shade], "x": [F1[0]], "y": [F2[0]],
                             "dw": [F1[-1] - F1[0]], "dh": [F2[-1] - F2[0]]}
        lines = DERIVED.get(region, "lines", lambda: level_lines(F1, F2, region.T_min, region.levels))
        # the legend lists these sources' renderers: sent in place, or not at all if unchanged, it is not rebuilt
        replace_data(self.contours, own_columns(lines), legend_columns=("label",))
        target = (v["F1_target"], v["F2_target"])
        # away from the start, the target and the target's class label (above or below it)
        above = (target[0], target[1] + (-0.1 if target[1] > F2[0] + 0.85 * (F2[-1] - F2[0]) else 0.1) * (F2[-1] - F2[0]))
        avoid = [(v["F1_start"], v["F2_start"]), target, above]
        labels = DERIVED.get(region, ("labels", *avoid), lambda: level_labels(
            lines, avoid, (F1[0], F2[0]), (F1[-1] - F1[0], F2[-1] - F2[0])))
        replace_data(self.level_text, own_columns(labels))
        free = (region.T_min_fault_free, region.levels[0])       # the same array while the limits stay (app.compute)
        if self._free_drawn is None or free[0] is not self._free_drawn[0] or free[1] != self._free_drawn[1]:
            lines_free = level_lines(F1, F2, region.T_min_fault_free, region.levels[:1])
            replace_data(self.fault_free, {"xs": lines_free["xs"], "ys": lines_free["ys"]})
            self._free_drawn = free
        replace_data(self.start, {"x": [v["F1_start"]], "y": [v["F2_start"]]})
        self._draw_target()
        Fa, lo, hi = region.Fa_hat, region.u_min, region.u_max
        set_changed(p.title, text=f"Regions, F̂a = ({Fa[0]:+.2f}, {Fa[1]:+.2f})")
        set_changed(self.limits, text=f"u1* \u2208 [{lo[0]:+.2f}, {hi[0]:+.2f}], "
                                      f"u2* \u2208 [{lo[1]:+.2f}, {hi[1]:+.2f}]")

    @param.depends("state.hidden", watch=True)
    def _draw_target(self) -> None:
        """The target in its class's colour and marker, with its label, and the proposed new target;
        while the class votes (``state.hidden``), the target in grey marked ``?``, and no new target."""
        result: Result = self.state.result
        if result is None or not result.complete:
            return
        region, v, c = result.region, result.values, result.classification
        F1, F2 = region.F1, region.F2
        target = (v["F1_target"], v["F2_target"])
        cls = HIDDEN if self.state.hidden else c.fault_class if c.plan_feasible else INFEASIBLE
        self.description.object = in_words(regions_description(result, self.state.hidden))
        replace_data(self.target, {"x": [v["F1_target"]], "y": [v["F2_target"]],
                                   "color": [CLASS_COLORS.get(cls, OFF_COLOR)],
                                   "marker": [CLASS_MARKERS.get(cls, "circle")], "label": [cls]})
        # keep the label inside the plot, also at 1024 px where "dynamically severe" takes most of its
        # width: beside the marker near the sides, centred above (or below) it in the middle
        at = (target[0] - F1[0]) / (F1[-1] - F1[0])
        top = target[1] > F2[0] + 0.85 * (F2[-1] - F2[0])
        align, dx = ("left", 14) if at < 0.33 else ("right", -16) if at > 0.67 else ("center", 0)
        dy = (-38 if top else 14) if align == "center" else (-30 if top else 8)
        set_changed(self.target_label, x=target[0], y=target[1], text=cls, text_align=align, x_offset=dx, y_offset=dy)
        if c.new_target is not None and not self.state.hidden:
            nx, ny = (float(a) for a in c.new_target)
            replace_data(self.new_target, {"x": [nx], "y": [ny]})
            set_changed(self.arrow, x_start=v["F1_target"], y_start=v["F2_target"], x_end=nx, y_end=ny, visible=True)
        else:
            replace_data(self.new_target, {"x": [], "y": []})
            set_changed(self.arrow, visible=False)

    def __panel__(self):
        return self._layout
