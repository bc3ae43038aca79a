"""The fault estimators side by side for the current scenario (:func:`ftc_core.compare_estimators`).

Computed only when asked (the button): every chosen estimator runs the current
scenario in the same closed loop on the same noise, in the worker pool on a
served page. The view overlays their fault estimates around each step and
their tracking errors, with the comparison table beside them.
"""
from __future__ import annotations

import html
import logging
from functools import partial

import numpy as np
import panel as pn
import param
from bokeh.models import ColumnDataSource, Range1d

from ..described import estimators_description
from ..downsample import minmax_decimate
from ..hold import held
from ..jobs import LatestJob, run_cost
from ..state import DashboardState
from ..style import VERDICT_COLORS, add_hover, explained, make_figure, style_legend
from ..widgets import HTML, Markdown, description_pane, in_words
from ftc_core import ESTIMATORS, Scenario
from ftc_core.compare import ESTIMATOR_COLORS, comparison_table, estimator_runs

log = logging.getLogger(__name__)

ZOOM = (-0.1, 0.4)                 # seconds around each fault step for the estimates
FAULT_FIG_WIDTH = 280              # px: the narrowest estimate plot, its title and ticks whole
ERROR_FLOOR = 1e-5                 # the log axis of the tracking errors starts here
TABLE_CSS = """
.ftc-estimators-table {border-collapse: collapse; font-size: 0.95em; margin: 4px 10px;}
.ftc-estimators-table td, .ftc-estimators-table th {border: 1px solid #999; padding: 2px 6px; text-align: right;}
.ftc-estimators-table th {font-weight: 600; text-align: left;}
"""
# table rows: (field, title, scale, decimals); times in ms
TABLE = (("delay", "delay [ms]", 1e3, 0), ("settling", "settling [ms]", 1e3, 0),
         ("overshoot", "overshoot [%]", 1e2, 1), ("noise_std_1", "noise f̂1", 1.0, 4),
         ("noise_std_2", "noise f̂2", 1.0, 4), ("peak_error_1", "peak e after f1", 1.0, 4),
         ("peak_error_2", "peak e after f2", 1.0, 4), ("steady_error", "steady e", 1.0, 4),
         ("detection_delay", "detection [ms]", 1e3, 1), ("false_alarms", "false alarms", 1.0, 0),
         ("run_time", "run [ms]", 1e3, 1))


def fault_windows(runs: dict, scenario: Scenario) -> dict[str, np.ndarray]:
    """Fault estimates of every run at full resolution around each step: ``dt`` is the time after
    the step ``T_a,i``; ``true{i}`` the injected fault, ``{name}_{i}`` the estimates."""
    sim = next(iter(runs.values())).sim
    n = int(round((ZOOM[1] - ZOOM[0]) / scenario.Ts)) + 1
    dt = ZOOM[0] + scenario.Ts * np.arange(n)
    out = {"dt": dt}
    for i in (1, 2):
        rows = np.round((getattr(scenario, f"ta{i}") + dt) / scenario.Ts).astype(int)   # t_k = k Ts
        inside = (rows >= 0) & (rows < len(sim.t))
        rows = np.clip(rows, 0, len(sim.t) - 1)

        def window(a: np.ndarray) -> np.ndarray:
            return np.where(inside, a[rows, i - 1], np.nan)

        out[f"true{i}"] = window(sim.fault)
        for name, run in runs.items():
            out[f"{name}_{i}"] = window(run.sim.fault_estimate)
    return out


def error_series(runs: dict) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Tracking error ``max_j |F_j - F_j*|`` of every run, decimated for display."""
    t = next(iter(runs.values())).sim.t
    columns = {}
    for name, run in runs.items():
        e = np.full(len(t), np.nan)
        err = np.max(np.abs(run.sim.tracking_error), axis=1)
        e[: len(err)] = np.maximum(err, ERROR_FLOOR)
        columns[name] = e
    return minmax_decimate(t, columns)


def compared_values(scenario: Scenario) -> dict:
    """The values a comparison depends on: all but the estimator and replanning, which it sets itself."""
    return {k: v for k, v in scenario.values().items() if k not in ("estimator", "replan")}


def table_html(table) -> str:
    """The comparison table, one column per estimator (it fits beside the plots), in the displayed
    units; every cell carries its field and raw value (``data-field``, ``data-value``)."""
    names = list(table.index)
    head = "<tr><th></th>" + "".join(f'<th data-estimator="{n}" style="color:{ESTIMATOR_COLORS[n]}">{n}</th>'
                                     for n in names) + "</tr>"
    rows = ["<tr><th>verdict</th>" + "".join(
        f'<td data-estimator="{n}" data-field="verdict" style="background:{VERDICT_COLORS[v]}">{v}</td>'
        for n, v in zip(names, table["verdict"])) + "</tr>"]
    for field, title, scale, decimals in TABLE:
        cells = "".join(f'<td data-estimator="{n}" data-field="{field}" data-value="{float(v)!r}">'
                        f'{"–" if v != v else f"{float(v) * scale:.{decimals}f}"}</td>'
                        for n, v in zip(names, table[field]))
        rows.append(f"<tr><th>{html.escape(title)}</th>{cells}</tr>")
    return f'<table class="ftc-estimators-table">{head}{"".join(rows)}</table>'


class EstimatorsView(pn.viewable.Viewer):
    """Fault estimates and tracking errors of the chosen estimators, and the comparison table."""

    state = param.ClassSelector(class_=DashboardState)

    explanation = ("**Estimators side by side.** *Compare* runs the current scenario once per chosen "
                   "estimator, in the same closed loop on the same noise (the original plan, without "
                   "replanning). *kernel*: the algebraic form of (10)-(11); *literal*: (10)-(11) as written; "
                   "*jacobi1*: the Jacobi N = 1 differentiator; *savgol*: Savitzky-Golay, slope at the newest "
                   "sample; *ekf*: an extended Kalman filter on the state and the faults, tuned to the "
                   "kernel's speed. Delay, settling and overshoot are measured without noise.")

    def __init__(self, **params):
        super().__init__(**params)
        names = list(ESTIMATORS)
        self.choice = pn.widgets.CheckButtonGroup(options=names, value=names, color="primary", variant="outline",
                                                  margin=(5, 10), css_classes=["ftc-estimator-choice"])
        self.button = pn.widgets.Button(label="Compare estimators", color="primary", margin=(5, 10))
        self.button.on_click(self.compare)
        self.note = Markdown("Press *Compare estimators* to run them on the current scenario.",
                             margin=(0, 10), css_classes=["ftc-estimators-note"])
        empty = {k: np.array([]) for k in ["dt", "true1", "true2"] + [f"{n}_{i}" for n in names for i in (1, 2)]}
        self.faults = ColumnDataSource(data=empty, name="estimators_faults")
        self.errors = ColumnDataSource(data={k: np.array([]) for k in ["t", *names]}, name="estimators_errors")
        self._lines = {n: [] for n in names}      # each estimator's lines: estimates 1, 2 and error
        self.fault_figs = [self._fault_figure(i) for i in (1, 2)]
        self.error_fig = make_figure("estimators_errors_fig", "Tracking error max |F - F*| (log scale)",
                                     "time t [s]", "error", y_axis_type="log", x_range=Range1d(0, 1),
                                     y_range=Range1d(ERROR_FLOOR, 1.0), height=260)
        for n in names:
            self._lines[n].append(self.error_fig.line("t", n, source=self.errors, color=ESTIMATOR_COLORS[n],
                                                      line_width=1.6, legend_label=n))
        add_hover(self.error_fig, self._lines[names[0]][-1:],
                  [("t", "@t{0.00} s")] + [(n, f"@{n}{{0.0000}}") for n in names])
        style_legend(self.error_fig, place="below", ncols=len(names))
        self.table = HTML("", stylesheets=[TABLE_CSS], css_classes=["ftc-estimators-table-pane"])
        self.description = description_pane(visible=False)          # shown with the first comparison
        self._jobs = LatestJob(pn.state.curdoc if self.state.background else None)
        self._generation = 0
        self._values: dict | None = None          # the scenario the shown comparison is for
        # side by side where there is room for both, else one above the other (a 1024 px projector)
        faults = pn.FlexBox(*(pn.Column(pn.pane.Bokeh(f, sizing_mode="stretch_width"), min_width=FAULT_FIG_WIDTH,
                                        styles={"flex": f"1 1 {FAULT_FIG_WIDTH}px"}) for f in self.fault_figs),
                            flex_wrap="wrap", sizing_mode="stretch_width")
        plots = pn.Column(faults,
                          pn.pane.Bokeh(self.error_fig, sizing_mode="stretch_width"),
                          sizing_mode="stretch_width", styles={"flex": "1 1 0"}, min_width=300)
        table = pn.Column(self.table, styles={"flex": "0 0 auto"})          # as wide as its columns
        self._layout = explained(pn.Row(self.choice, self.button), self.note,
                                 pn.FlexBox(plots, table, flex_wrap="wrap", sizing_mode="stretch_width"),
                                 self.description, text=self.explanation)

    def _fault_figure(self, i: int):
        """Estimates of fault ``i`` around its step, one line per estimator, the injected fault thick."""
        p = make_figure(f"estimators_fault{i}_fig", f"Estimates of f_a,{i}",
                        f"t - T_a,{i} [s]", f"f̂_a,{i}", x_range=Range1d(*ZOOM), y_range=Range1d(-1, 1), height=260)
        true = p.line("dt", f"true{i}", source=self.faults, color="black", line_width=3, line_dash="dashed",
                      legend_label="injected")
        for n in ESTIMATORS:
            self._lines[n].append(p.line("dt", f"{n}_{i}", source=self.faults, color=ESTIMATOR_COLORS[n],
                                         line_width=1.0 if n == "literal" else 1.8, legend_label=n))
        add_hover(p, [true], [("t - T_a", "@dt{0.000} s"), ("injected", f"@true{i}{{0.000}}")]
                  + [(n, f"@{n}_{i}{{0.000}}") for n in ESTIMATORS])
        style_legend(p, place="below", ncols=3)
        return p

    def compare(self, event=None) -> None:
        """Run the comparison of the chosen estimators for the current scenario: in the worker pool
        on a served page (published on the session's event loop), else at once."""
        names = [n for n in ESTIMATORS if n in self.choice.value]
        if not names:
            self.note.object = "Choose at least one estimator."
            return
        self._generation += 1
        gen, scenario = self._generation, self.state.scenario.copy()
        self._layout.loading = True
        self._jobs.request(lambda: partial(self._show, gen, scenario, *self._work(scenario, names)),
                           len(names) * run_cost(scenario))

    @staticmethod
    def _work(scenario: Scenario, names: list[str]) -> tuple:
        """``(runs, table, error)``: the runs and their table, or the reason they failed."""
        try:
            runs = estimator_runs(scenario, names, repeats=1)
            return runs, comparison_table(runs), None
        except Exception as exc:          # never a traceback in the page; the log keeps it
            log.error("estimator comparison failed", exc_info=exc)
            return None, None, f"{type(exc).__name__}: {exc}"

    def _show(self, gen: int, scenario: Scenario, runs, table, error) -> None:
        """Publish the comparison of request ``gen`` (a later request supersedes it)."""
        if gen != self._generation:
            return
        with held(self._jobs.doc):
            self._draw(scenario, runs, table, error)

    def _draw(self, scenario: Scenario, runs, table, error) -> None:
        """Show the runs of ``scenario`` and their table (or why the comparison failed)."""
        self._layout.loading = False
        if error is not None:
            self.note.object = f"The comparison failed ({html.escape(error)})."
            self.description.visible = False          # the words of an earlier comparison would mislead
            return
        windows = fault_windows(runs, scenario)
        blank = np.full(len(windows["dt"]), np.nan)
        faults = {k: windows.get(k, blank) for k in self.faults.data}       # estimators not chosen: no line
        t, errors = error_series(runs)
        blank = np.full(len(t), np.nan)
        for n, lines in self._lines.items():
            for line in lines:
                line.visible = n in runs
        for p in (*self.fault_figs, self.error_fig):         # no legend entry for what is not drawn
            for item in p.legend[0].items:
                item.visible = all(r.visible for r in item.renderers)
        self.faults.data = faults
        self.errors.data = {"t": t, **{n: errors.get(n, blank) for n in ESTIMATORS}}
        self.table.object = table_html(table)
        self.description.param.update(object=in_words(estimators_description(table)), visible=True)
        for i, p in zip((1, 2), self.fault_figs):
            fa = getattr(scenario, f"fa{i}")
            lo, hi = sorted((0.0, fa))
            pad = 0.6 * abs(fa) if fa else 0.1
            p.y_range.start, p.y_range.end = lo - pad, hi + pad
        self.error_fig.x_range.start, self.error_fig.x_range.end = 0.0, float(t[-1])
        self._values = compared_values(scenario)
        off = " The literal form leaves the axes of the estimates." if "literal" in runs else ""
        self.note.object = (f"Compared {', '.join(runs)} on the current scenario (noise ±{scenario.noise:g}, "
                            f"seed {scenario.seed}).{off}")

    @param.depends("state.result", watch=True)
    def _stale(self) -> None:
        """Say so when the scenario has changed since the comparison shown."""
        if self._values is not None and self._values != compared_values(self.state.scenario):
            self.note.object = ("The comparison shown is for an earlier scenario: press *Compare estimators* "
                                "to update it.")

    def __panel__(self):
        return self._layout
