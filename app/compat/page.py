"""The page's own resources: no MathJax bundle (:mod:`app.main`), and BokehJS's style sheets rewritten
only when their text changes (:mod:`app.main`, each paint in the browser)."""
from __future__ import annotations

import panel.io.resources
from bokeh.document import Document
from bokeh.models import CustomJS


# -- Panel's MathJax bundle: ``panel.io.resources._panel_use_mathjax`` -----------------------------------
def skip_mathjax() -> None:
    """Send no MathJax: Panel adds Bokeh's MathJax bundle to any page with an HTML pane
    (``panel.io.resources._panel_use_mathjax``), in case it holds TeX; the dashboard writes its
    notation in Unicode."""
    panel.io.resources._panel_use_mathjax = lambda roots: False


# -- BokehJS's InlineStyleSheet: a <style> rewritten only when its text changes (app.main, each paint) ----
# Each renderer's paint writes its position style sheet again (``RendererView.update_position`` ->
# ``InlineStyleSheet.replace`` -> ``_update``: ``this.el.textContent = css``), mostly with the text it
# has. Each write invalidates the page's style, and the next CSS variable a visual reads
# (``getComputedStyle(el).getPropertyValue``) recalculates it: one style recalculation of the whole
# page per renderer and paint, which grows with the page (the template's, not a bare plot's). No
# option or public hook skips the write; BokehJS exposes its modules as ``Bokeh.require``.
SAME_STYLE_KEPT_JS = """
if (!window.__ftc_same_style_kept) {
  window.__ftc_same_style_kept = true;
  const sheet = Bokeh.require("core/dom").InlineStyleSheet.prototype;
  const write = sheet._update;
  sheet._update = function (css) { if (this.el.textContent !== css) write.call(this, css); };
}"""


def keep_same_style_sheets(doc: Document) -> None:
    """Once the page of ``doc`` is ready in the browser, BokehJS leaves a style sheet alone when it
    is given the text it already has (its paints then recalculate the page's style only on a change)."""
    doc.js_on_event("document_ready", CustomJS(code=SAME_STYLE_KEPT_JS))

