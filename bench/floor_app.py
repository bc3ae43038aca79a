"""The framework floor for bench_dashboard.py: one slider, 20 000-point lines.

``panel serve bench/floor_app.py``: on slider release the lines' data (x, y)
are recomputed and replaced in place, the least any Panel + Bokeh view can do.
The slider is the dashboard's own (:class:`app.widgets.ReleaseSlider`), so both
pages pay the same framework costs. ``?plots=N`` shows N such plots (one by
default), each with its own line, all replaced on one release: with as many
plots as the dashboard's first screen, the floor of that screen.
"""
import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource
from bokeh.plotting import figure

from app.hold import held
from app.widgets import ReleaseSlider

N_POINTS = 20_000
MAX_PLOTS = 8

pn.extension()

arg = (pn.state.session_args.get("plots") or [b"1"])[0]
n_plots = min(max(int(arg), 1), MAX_PLOTS) if arg.isdigit() else 1
x = np.linspace(0.0, 20.0, N_POINTS)
sources = [ColumnDataSource(data={"x": x, "y": np.sin(x + k)}, name="floor_source" + (f"_{k}" if k else ""))
           for k in range(n_plots)]
figs = []
for k, source in enumerate(sources):
    fig = figure(name=f"floor_fig_{k}", height=300, sizing_mode="stretch_width", title="20 000-point line")
    fig.line("x", "y", source=source)
    figs.append(pn.pane.Bokeh(fig, sizing_mode="stretch_width"))
slider = ReleaseSlider(name="Frequency", start=0.1, end=3.0, step=0.01, value=1.0)


def redraw(event) -> None:
    """New data for every line on each slider release (one patch, as the dashboard sends)."""
    with held(pn.state.curdoc):
        for k, source in enumerate(sources):
            source.data = {"x": x, "y": np.sin(event.new * x + k)}


slider.param.watch(redraw, "value_throttled")
grid = pn.GridBox(*figs, ncols=2 if n_plots > 1 else 1, sizing_mode="stretch_width")
pn.Column(slider, grid, sizing_mode="stretch_width").servable()
