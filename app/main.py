"""Entry point of the classroom dashboard: ``panel serve app/main.py``.

Each browser session gets its own :class:`app.state.DashboardState`.
"""
import panel as pn

from app.dashboard import Dashboard
from app.state import DashboardState
from app.warmup import warm_up

warm_up()
pn.extension()

dashboard = Dashboard(state=DashboardState(background=True))   # computations off the event loop
dashboard.sync_url()
dashboard.template().servable()
