"""Entry point of the classroom dashboard: ``panel serve app/main.py``.

Each browser session gets its own :class:`app.state.DashboardState`.

``panel serve`` runs this file as a script, not as a module of its package: it takes its
package's name from its folder (``app`` in the source tree, ``ftc_dashboard`` when installed)
so that the imports below are relative, as in the rest of the package.
"""
import contextlib
import sys
from pathlib import Path

import panel as pn
from bokeh.settings import settings

_FOLDER = Path(__file__).resolve().parent
if str(_FOLDER.parent) not in sys.path:
    sys.path.insert(0, str(_FOLDER.parent))
__package__ = _FOLDER.name

from .classroom import arrange_pages
from .compat import (accessible_views, keep_design_modifiers, keep_same_style_sheets, keep_stable_defaults,
                     patch_css_from_the_index, refer_to_synced_models, serialise_set_values_only, skip_mathjax)
from .connection import watch_connection
from .dashboard import Dashboard
from .lecture import hall
from .memory import collect_after_session
from .state import DashboardState
from .stock import stock_mode
from .warmup import warm_up



def lecture_page(dashboard: Dashboard):
    """The page's part of a lecture (app/lecture/page.py), if this server may hold one (it has a
    lecturer's key); None else: the page is as without lecture mode."""
    if hall.lecturer_key() is None:
        return None
    from .lecture.page import LecturePage
    return LecturePage(dashboard, hall.store(), hall.lesson(), hall.record, hall.students_url())


PATCHED = not stock_mode()                            # FTC_STOCK=1: Panel's and Bokeh's own code (app/stock.py)
warm_up()
if PATCHED:
    arrange_pages()                                   # arrival order; pages built ahead (app.classroom)
pn.extension()
if PATCHED:
    skip_mathjax()                                    # the notation is Unicode: no TeX to typeset
    keep_stable_defaults()                            # Bokeh's and Panel's rework of each page done once
    keep_design_modifiers()
    serialise_set_values_only()                       # a page's pull and HTML on the event loop: cheaper
    patch_css_from_the_index()
    refer_to_synced_models()                          # a patch message without a map of every model's ref
    # the page's model graph and its ~600 model callbacks' signatures are checked by the tests
    # (tests/test_app_compat.py), not again on each build
    settings.perform_document_validation.set_value(False)
    settings.perform_error_diagnostics.set_value(False)

doc = pn.state.curdoc
# the document's model graph is walked once, when the page is complete, not on each of its roots
# (half of the page's build time; the build runs on the server's one event loop)
with doc.models.freeze() if doc is not None else contextlib.nullcontext():
    state = DashboardState(background=True)          # computations off the event loop
    dashboard = Dashboard(state=state)
    dashboard.sync_url()
    state.settle_first()                              # a small first run is sent with the page
    lecture = lecture_page(dashboard)                 # None on a server without a lecturer's key
    dashboard.template(top=lecture.slot if lecture is not None else None).servable()
    if doc is not None:
        if PATCHED:
            keep_same_style_sheets(doc)               # the browser's paints restyle the page only on a change
        watch_connection(doc)                         # a lost connection said at once, the page back by itself
        accessible_views(doc)                         # names, roles, tab keys, focus kept (app/compat/aria.js)
pn.state.on_session_destroyed(collect_after_session)   # its garbage is collected soon after (app/memory.py)
