"""Entry point of the classroom dashboard: ``panel serve app/main.py``.

Each browser session gets its own :class:`app.state.DashboardState`.
"""
import contextlib

import panel as pn
import panel.io.resources

from app.dashboard import Dashboard
from app.memory import collect_after_session
from app.state import DashboardState
from app.warmup import warm_up

warm_up()
pn.extension()
# Panel sends Bokeh's MathJax bundle (1.8 of the page's 5.2 MB of scripts) to any page with an HTML
# pane, in case it holds TeX; this page writes its notation in Unicode, so every student's browser
# is spared it
panel.io.resources._panel_use_mathjax = lambda roots: False

doc = pn.state.curdoc
# the document's model graph is walked once, when the page is complete, not on each of its roots
# (half of the page's build time; the build runs on the server's one event loop)
with doc.models.freeze() if doc is not None else contextlib.nullcontext():
    state = DashboardState(background=True)          # computations off the event loop
    dashboard = Dashboard(state=state)
    dashboard.sync_url()
    state.settle_first()                              # a small first run is sent with the page
    dashboard.template().servable()
pn.state.on_session_destroyed(collect_after_session)   # its garbage is collected soon after (app/memory.py)
