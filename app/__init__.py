"""Classroom dashboard for :mod:`ftc_core` (``panel serve app/main.py``).

One :class:`app.state.DashboardState` per browser session wraps one
:class:`ftc_core.Scenario`, runs the heavy work once per change and publishes
a :class:`app.compute.Result`; the views in :mod:`app.views` redraw from it in place.
"""
