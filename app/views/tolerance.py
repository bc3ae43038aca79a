"""The fault-tolerance map: fault class over the amplitudes ``(F_a1, F_a2)``, current fault marked."""
from __future__ import annotations

import numpy as np
import panel as pn
import param
from bokeh.models import ColumnDataSource, LabelSet, Legend, LegendItem, LinearColorMapper, Range1d
from scipy.ndimage import distance_transform_edt

from ..compute import Result
from ..described import tolerance_description
from ..state import DashboardState
from ..style import CLASS_COLORS, CLASS_MARKERS, CLASS_NAMES, add_hover, explained, make_figure, style_legend
from ..widgets import Markdown, description_pane, in_words


def tolerance_image(tmap) -> dict[str, list]:
    """The map as one image of class codes, with class names and ``T_min`` per pixel for the hover."""
    codes = np.asarray(tmap.classes, dtype=np.int8)
    dx = float(tmap.Fa1[1] - tmap.Fa1[0]) if len(tmap.Fa1) > 1 else 1.0
    dy = float(tmap.Fa2[1] - tmap.Fa2[0]) if len(tmap.Fa2) > 1 else 1.0
    names = np.array(CLASS_NAMES)[codes]
    return {"image": [codes.astype(np.float32)], "T_min": [np.asarray(tmap.T_min, dtype=np.float32)],
            "class_name": [names.tolist()],
            "x": [float(tmap.Fa1[0]) - dx / 2], "y": [float(tmap.Fa2[0]) - dy / 2],
            "dw": [float(tmap.Fa1[-1] - tmap.Fa1[0]) + dx], "dh": [float(tmap.Fa2[-1] - tmap.Fa2[0]) + dy]}


SHAPES_PER_AXIS = 9
"""The map's classes are drawn as shapes too (colour is never the only carrier): this many per axis."""


def tolerance_shapes(tmap, n: int = SHAPES_PER_AXIS) -> dict[str, list]:
    """A coarse ``n`` x ``n`` sample of the map as points with the marker of their class."""
    codes = np.asarray(tmap.classes)
    rows = np.unique(np.linspace(0, codes.shape[0] - 1, n).round().astype(int))
    cols = np.unique(np.linspace(0, codes.shape[1] - 1, n).round().astype(int))
    cells = [(r, c) for r in rows for c in cols]
    names = [CLASS_NAMES[int(codes[r, c])] for r, c in cells]
    return {"x": [float(tmap.Fa1[c]) for _, c in cells], "y": [float(tmap.Fa2[r]) for r, _ in cells],
            "marker": [CLASS_MARKERS[name] for name in names], "class_name": names}


def tolerance_labels(tmap) -> dict[str, list]:
    """One word per class on the map (colour is never the only carrier): each class present is named
    at its cell farthest from the other classes and from the map's edges (a sliver too, on its cell)."""
    codes = np.asarray(tmap.classes)
    out = {"x": [], "y": [], "text": []}
    for k, name in enumerate(CLASS_NAMES):
        inside = np.pad(codes == k, 1)                 # the edges count as another class
        if not inside.any():
            continue
        r, c = np.unravel_index(np.argmax(distance_transform_edt(inside)), inside.shape)
        out["x"].append(float(tmap.Fa1[c - 1]))
        out["y"].append(float(tmap.Fa2[r - 1]))
        out["text"].append(name)
    return out


def _interval(pair) -> str:
    lo, hi = (float(a) for a in pair)
    return "none" if np.isnan(lo) or np.isnan(hi) else f"[{lo:+.2f}, {hi:+.2f}]"


def margins_text(margins) -> str:
    """The margins as a Markdown table: tolerated amplitudes of a single fault per actuator."""
    rows = ["| single fault | accommodable | reachable by T_f,max |", "|---|---|---|"]
    for i in (0, 1):
        rows.append(f"| F_a,{i + 1} | {_interval(margins.accommodable[i])} | {_interval(margins.reachable[i])} |")
    return "\n".join(rows)


class ToleranceView(pn.viewable.Viewer):
    """Which faults the current target and limits tolerate, and where the current fault lies."""

    state = param.ClassSelector(class_=DashboardState)

    explanation = ("**Fault-tolerance map.** For the current start, target, limits and times: the "
                   "class a step fault of amplitudes *(F_a,1, F_a,2)* would have if known from the start. "
                   "Each class also has its shape (circle, triangle, crossed square) on a grid over the map, and its "
                   "name where it is widest. "
                   "Circled cross: the injected fault; diamond: its estimate.")

    def __init__(self, **params):
        super().__init__(**params)
        p = make_figure("tolerance_fig", "Fault-tolerance map", "fault amplitude F_a,1",
                        "fault amplitude F_a,2", height=430, x_range=Range1d(-1, 1), y_range=Range1d(-1, 1))
        self.figure = p
        self.cells = ColumnDataSource(data={k: [] for k in ("image", "T_min", "class_name", "x", "y", "dw", "dh")},
                                      name="tolerance_cells")
        mapper = LinearColorMapper(palette=[CLASS_COLORS[c] for c in CLASS_NAMES], low=-0.5, high=2.5)
        image = p.image("image", x="x", y="y", dw="dw", dh="dh", source=self.cells, color_mapper=mapper,
                        alpha=0.85)
        add_hover(p, [image], [("F_a", "($x{0.00}, $y{0.00})"), ("class", "@class_name"),
                               ("T_min", "@T_min{0.0} s")], mode="mouse")
        self.shapes = ColumnDataSource(data={k: [] for k in ("x", "y", "marker", "class_name")}, name="tolerance_shapes")
        p.scatter("x", "y", marker="marker", source=self.shapes, size=11, fill_color="white", fill_alpha=0.9,
                  line_color="black", line_width=1.2)
        self.words = ColumnDataSource(data={"x": [], "y": [], "text": []}, name="tolerance_words")
        p.add_layout(LabelSet(x="x", y="y", text="text", source=self.words, text_font_size="12pt",
                              text_font_style="bold", text_color="#111111", text_align="center",
                              text_baseline="middle", background_fill_color="white", background_fill_alpha=0.85))
        injected = dict(marker="circle_x", fill_color="white", line_color="black", line_width=2.5)
        estimated = dict(marker="diamond", fill_color="white", line_color="black", line_width=2)
        self.current = ColumnDataSource(data={"x": [], "y": []}, name="tolerance_current")
        p.scatter("x", "y", source=self.current, size=22, **injected)
        self.estimate = ColumnDataSource(data={"x": [], "y": []}, name="tolerance_estimate")
        p.scatter("x", "y", source=self.estimate, size=18, **estimated)
        # legend keys drawn from one point outside the data, so each shows its symbol
        keys = [(c, dict(marker=CLASS_MARKERS[c], fill_color=CLASS_COLORS[c], line_color="black")) for c in CLASS_NAMES]
        keys += [("injected fault", injected), ("estimated fault", estimated)]
        p.add_layout(Legend(items=[LegendItem(label=label, renderers=[p.scatter([np.nan], [np.nan], size=16, **style)])
                                   for label, style in keys]))
        style_legend(p, place="below", ncols=2)
        self._map = None
        self.margins = Markdown("", margin=(0, 10), sizing_mode="stretch_width")
        self.description = description_pane()
        self._layout = explained(pn.pane.Bokeh(p, sizing_mode="stretch_width"), self.description, self.margins,
                                 text=self.explanation)
        if self.state.result is not None:
            self.refresh()

    @param.depends("state.updating_regions", watch=True)
    def _busy(self) -> None:
        self._layout.loading = self.state.updating_regions

    @param.depends("state.result", "state.hidden", watch=True)
    def refresh(self) -> None:
        """Redraw the map (only when it changed), move the markers and say it in words."""
        result: Result = self.state.result
        if not result.complete:
            return
        tmap, v = result.tolerance, result.values
        if tmap is not self._map:
            self._map = tmap
            data = tolerance_image(tmap)
            self.cells.data = data
            self.shapes.data = tolerance_shapes(tmap)
            self.words.data = tolerance_labels(tmap)
            p = self.figure
            p.x_range.start, p.x_range.end = data["x"][0], data["x"][0] + data["dw"][0]
            p.y_range.start, p.y_range.end = data["y"][0], data["y"][0] + data["dh"][0]
            self.margins.object = margins_text(result.margins)
        self.current.data = {"x": [v["fa1"]], "y": [v["fa2"]]}
        Fa = result.classification.Fa_hat
        self.estimate.data = {"x": [float(Fa[0])], "y": [float(Fa[1])]}
        self.description.object = in_words(tolerance_description(result, self.state.hidden))

    def __panel__(self):
        return self._layout
