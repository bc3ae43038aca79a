"""The framework floor for bench_dashboard.py: one slider, one 20 000-point line.

``panel serve bench/floor_app.py``: on slider release the line's data (x, y)
is recomputed and replaced in place, the least any Panel + Bokeh view can do.
The slider is the dashboard's own (:class:`app.widgets.ReleaseSlider`), so both
pages pay the same framework costs.
"""
import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource
from bokeh.plotting import figure

from app.widgets import ReleaseSlider

N_POINTS = 20_000

pn.extension()

x = np.linspace(0.0, 20.0, N_POINTS)
source = ColumnDataSource(data={"x": x, "y": np.sin(x)}, name="floor_source")
fig = figure(name="floor_fig", height=300, sizing_mode="stretch_width", title="20 000-point line")
fig.line("x", "y", source=source)
slider = ReleaseSlider(name="Frequency", start=0.1, end=3.0, step=0.01, value=1.0)


def redraw(event) -> None:
    """New data for the line on every slider release."""
    source.data = {"x": x, "y": np.sin(event.new * x)}


slider.param.watch(redraw, "value_throttled")
pn.Column(slider, pn.pane.Bokeh(fig, sizing_mode="stretch_width"), sizing_mode="stretch_width").servable()
