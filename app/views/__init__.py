"""Views of the dashboard: each subclasses :class:`panel.viewable.Viewer`, reads
:attr:`app.state.DashboardState.result` and updates its Bokeh sources in place."""
