"""Entry point of the classroom dashboard: ``panel serve app/main.py``.

Each browser session gets its own :class:`app.state.DashboardState`.
"""
import panel as pn

from app.dashboard import Dashboard
from app.warmup import warm_up

warm_up()
pn.extension()

dashboard = Dashboard()
dashboard.sync_url()
dashboard.template().servable()
