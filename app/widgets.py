"""Widgets and text panes tuned for the dashboard (the Panel internals they override: :mod:`app.compat`;
in stock mode, ``FTC_STOCK=1`` (:mod:`app.stock`), the slider's debounce is Panel's own)."""
from __future__ import annotations

import html
from collections.abc import Callable

import panel as pn
import param

from .compat import KeptStyleSheets, NoDebounce
from .rules import whole_number  # noqa: F401 (app.widgets.whole_number stays a public name: app.rules holds it)
from .stock import stock_mode
from .style import TEXT_STYLE
from .views.sources import set_changed


# The Bootstrap theme fades a slider handle's colour over 0.15 s when it is pressed and released. A
# colour is not animated by the compositor: each frame of the fade restyles, paints and composites the
# whole page again, in software without a GPU, on the cores that compute the released value's run.
HANDLE_NO_FADE = ".noUi-handle { transition: none; }"
# a finger's handle on a phone or a tablet: at least 24 x 24 px (WCAG 2.5.8), the bar centred on it
HANDLE_FOR_FINGERS = ("@media (pointer: coarse), (max-width: 900px) { :host { --handle-width: 24px !important; "
                      "--handle-height: 28px !important; --slider-size: 12px !important; } }")


PATCHED = not stock_mode()


class ReleaseSlider(*((NoDebounce,) if PATCHED else ()), pn.widgets.FloatSlider):
    """A float slider whose changes reach Python on the next tick, with a handle that changes colour
    at once (:data:`HANDLE_NO_FADE`).

    The dashboard acts on the release only (``value_throttled``), a single
    event, so Panel's debounce would only add latency; the ``value`` updates
    sent while dragging have no watcher and cost next to nothing.
    """

    def __init__(self, **params):
        params["stylesheets"] = [*params.get("stylesheets", []), HANDLE_NO_FADE, HANDLE_FOR_FINGERS]
        super().__init__(**params)


class WholeNumberInput(pn.widgets.FloatInput):
    """A number box for a whole number, checked in Python, not in the browser.

    Bokeh's integer box drops a typed ``.`` ("1.5" becomes 15) and clamps a value
    beyond its ``low``/``high`` without redrawing, so the box can show a number
    its model does not hold. This box sends every number typed; its owner accepts
    it or refuses it with the reason (:func:`app.rules.whole_number`) and puts the box back.
    """


class TextPane(KeptStyleSheets):
    """A text pane whose updates keep its style sheets and set only the properties that changed; in stock
    mode too: Panel's own update of a pane in a tab not shown points the page's loading.css at Panel's CDN,
    which a classroom without internet cannot load (found by ``pytest --stock``, docs/design.md)."""

    _set_properties = staticmethod(set_changed)


class HTML(TextPane, pn.pane.HTML):
    """``pn.pane.HTML`` whose text updates keep its style sheets."""


class Markdown(TextPane, pn.pane.Markdown):
    """``pn.pane.Markdown`` whose text updates keep its style sheets."""


class Alert(TextPane, pn.pane.Alert):
    """``pn.pane.Alert`` whose text updates keep its style sheets."""


class ActionHTML(pn.custom.JSComponent):
    """HTML drawn by the server whose buttons tell the server they were pressed.

    Each element with ``data-action`` (and optionally ``data-value``) sends ``{"action", "value"}``
    when clicked (:attr:`on_action` is called with them, on the session's event loop); a disabled
    button sends nothing. The browser only reports the press: what it may do is decided by the
    server (a forged message is just another press, checked the same way).
    """

    html = param.String(default="", doc="The HTML shown (built and escaped by the server).")

    _esm = """
    export function render({ model, el }) {
      const draw = () => { el.innerHTML = model.html }
      el.addEventListener("click", (event) => {
        const pressed = event.target.closest("[data-action]")
        if (pressed && !pressed.disabled) {
          model.send_msg({action: pressed.dataset.action, value: pressed.dataset.value || ""})
        }
      })
      model.on("html", draw)
      draw()
    }"""

    def __init__(self, on_action: Callable[[str, str], None] | None = None, **params):
        super().__init__(**params)
        self.on_action = on_action          # called as on_action(action, value) for each press (not sent)

    def _handle_msg(self, msg) -> None:
        if self.on_action is None or not isinstance(msg, dict):
            return
        action, value = msg.get("action"), msg.get("value", "")
        if isinstance(action, str) and isinstance(value, str):
            self.on_action(action, value)


def description_pane(visible: bool = True) -> HTML:
    """The text alternative of a plot, below it (``ftc-described``): set with :func:`in_words`."""
    return HTML("", css_classes=["ftc-described"], styles=TEXT_STYLE, margin=(0, 10), sizing_mode="stretch_width",
                visible=visible)


def in_words(text: str) -> str:
    """A plot's description as the pane of :func:`description_pane` shows it."""
    return f"<p><b>In words.</b> {html.escape(text)}</p>"
