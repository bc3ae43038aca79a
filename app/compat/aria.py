"""The accessibility fences in BokehJS: slider handles and spin buttons named, tab headers as ARIA tabs,
focus kept by a re-rendered button (``app/compat/aria.js``, run in the page once it is ready).

Measured on bokeh 3.9.2 and panel 1.9.6 (:data:`app.compat.MEASURED_ON`). BokehJS draws a slider's
handles (noUiSlider's ``div role="slider"``) without a name, the up and down buttons of a number box
(``Spinner``) without text, and the tab headers as plain ``div``\\ s that a click alone opens; a button
whose label or ``disabled`` changes is drawn anew and the keyboard focus drops to the page's body.
No option or public hook names them, so ``aria.js`` wraps ``AbstractSliderView.render``,
``SpinnerView._render_input``, ``TabsView._update_headers``/``update_active`` and
``AbstractButtonView.render`` (from ``Bokeh.require``), and does the views already drawn once;
``tests/test_app_compat_aria.py`` checks those methods in the shipped BokehJS, and the browser tests the page.
"""
from __future__ import annotations

from pathlib import Path

from bokeh.document import Document
from bokeh.models import CustomJS

ARIA_JS = (Path(__file__).with_name("aria.js")).read_text()
"""The script: names, roles, tab keys and kept focus (idempotent: it runs once per page)."""


def accessible_views(doc: Document) -> None:
    """Once the page of ``doc`` is ready in the browser, its BokehJS views get names, roles and keys."""
    doc.js_on_event("document_ready", CustomJS(code=ARIA_JS))
