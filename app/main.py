"""Entry point of the classroom dashboard: ``panel serve app/main.py``.

Each browser session gets its own :class:`app.state.DashboardState`.
"""
import contextlib

import panel as pn

from app.compat import skip_mathjax
from app.dashboard import Dashboard
from app.state import DashboardState
from app.warmup import warm_up

warm_up()
pn.extension()
skip_mathjax()                                        # the notation is Unicode: no TeX to typeset

doc = pn.state.curdoc
# the document's model graph is walked once, when the page is complete, not on each of its roots
# (half of the page's build time; the build runs on the server's one event loop)
with doc.models.freeze() if doc is not None else contextlib.nullcontext():
    state = DashboardState(background=True)          # computations off the event loop
    dashboard = Dashboard(state=state)
    dashboard.sync_url()
    state.settle_first()                              # a small first run is sent with the page
    dashboard.template().servable()
