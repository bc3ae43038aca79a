"""The fence: every use of a Panel or Bokeh private name, each a thin adapter with its reason.

Measured on panel 1.9.6 and bokeh 3.9.2 (:data:`MEASURED_ON`; ``pyproject.toml`` pins their minor
versions). ``tests/test_app_compat.py`` (and ``tests/test_app_compat_aria.py`` for BokehJS) has a
canary for each against the real upstream object: the name is there, with the signature and the
behaviour that the adapter assumes. Nothing here imports another module of the app: the parts that
use an adapter (the views, :mod:`app.hold`, :mod:`app.classroom`) import it from here.

* :mod:`.owner` -- the browser a served session belongs to (``_panel_session_user``, ``bind_request_user``);
* :mod:`.hold` -- a held block's changes as one PATCH-DOC (``ServerSession``'s writes);
* :mod:`.widgets` -- no debounce of a released slider, text panes that keep their style sheets;
* :mod:`.page` -- no MathJax, style sheets rewritten in the browser only when their text changes;
* :mod:`.cheaper` -- a page's build, pull and HTML worked out once where upstream repeats it (performance only);
* :mod:`.server` -- the server's page GET, build and PULL-DOC as hooks for :mod:`app.classroom` (performance only);
* :mod:`.refs` -- a PATCH-DOC message without a map of every synced model's ref (performance only);
* :mod:`.aria` -- names, roles and keys that BokehJS does not give (``aria.js``, in the browser).

Stock mode (``FTC_STOCK=1``, :func:`app.stock.stock_mode`) installs none of the performance-only ones.
"""
from __future__ import annotations

MEASURED_ON = {"panel": "1.9.6", "bokeh": "3.9.2"}

from .aria import ARIA_JS, accessible_views  # noqa: E402
from .cheaper import (keep_design_modifiers, keep_stable_defaults, patch_css_from_the_index,  # noqa: E402
                      serialise_set_values_only)
from .hold import collected_patches, locked_session, queue_as_one  # noqa: E402
from .owner import hand_over, session_user  # noqa: E402
from .page import SAME_STYLE_KEPT_JS, keep_same_style_sheets, skip_mathjax  # noqa: E402
from .refs import SyncedRefsSerializer, refer_to_synced_models  # noqa: E402
from .server import (addressed, answer_page_gets, answer_pulls, build_documents_in, fresh_token,  # noqa: E402
                     holds_its_token_once, pull_reply, with_fresh_token)
from .widgets import KeptStyleSheets, NoDebounce  # noqa: E402

__all__ = ["MEASURED_ON", "ARIA_JS", "accessible_views", "keep_design_modifiers", "keep_stable_defaults",
           "patch_css_from_the_index", "serialise_set_values_only", "collected_patches", "locked_session",
           "queue_as_one", "hand_over", "session_user", "SAME_STYLE_KEPT_JS", "keep_same_style_sheets",
           "skip_mathjax", "addressed", "answer_page_gets", "answer_pulls", "build_documents_in", "fresh_token",
           "holds_its_token_once", "pull_reply", "with_fresh_token", "SyncedRefsSerializer", "refer_to_synced_models", "KeptStyleSheets", "NoDebounce"]
