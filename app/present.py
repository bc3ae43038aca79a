"""Presentation mode, for the back row: larger type and thicker lines on one switch (``present=true``).

The page's own text grows through CSS custom properties set on the document's root
(:data:`PRESENT_CSS`, on while the root has the class ``ftc-present``): they are inherited into every
shadow root, where BokehJS sizes its widgets from ``--bokeh-font-size`` and the dashboard its text
panes from ``--ftc-text-size``. The plots are Bokeh models drawn on canvases, so their fonts, line
widths and marker sizes are scaled on the server (:class:`Scaled`), each from the value it has
outside presentation mode, so that switching back gives exactly the page as it was.
"""
from __future__ import annotations

import re
from collections.abc import Iterable

import panel as pn
import param
from bokeh.model import Model

FONT_SCALE = 1.45                   # 12pt -> 17.4pt: read from the back of a lecture room
LINE_SCALE = 2.0                    # a 2 px line is 4 px
MARKER_SCALE = 1.3
SCALED = {"text_font_size": FONT_SCALE, "axis_label_text_font_size": FONT_SCALE,
          "major_label_text_font_size": FONT_SCALE, "label_text_font_size": FONT_SCALE,
          "title_text_font_size": FONT_SCALE, "glyph_width": FONT_SCALE, "glyph_height": FONT_SCALE,
          "line_width": LINE_SCALE, "axis_line_width": LINE_SCALE, "major_tick_line_width": LINE_SCALE,
          "size": MARKER_SCALE, "height": MARKER_SCALE}
"""Each property a plot's models scale in presentation mode, by its factor (numbers and CSS sizes only:
a property given by a column of the data is left as it is); a figure's height too, for its larger labels."""
CSS_SIZE = re.compile(r"^(\d+(?:\.\d+)?)(px|pt|em|rem)$")

WIDE_ENOUGH = 1500
"""From this width [CSS px] on, the plots stay in two columns in presentation mode (below, one column at
the page's width: a 1024 px projector shows them large)."""
PRESENT_CSS = f"""
html.ftc-present {{ font-size: 125%; --bokeh-font-size: 17px; --ftc-text-size: 21px; --sidebar-width: 400px;
                   --ftc-timeline-wrap: normal; }}
@media (max-width: {WIDE_ENOUGH - 1}px) {{ html.ftc-present {{ --ftc-column-basis: 100%; }} }}
html.ftc-present #header .title {{ font-size: 24px; }}
"""
"""The page in presentation mode: its text (Bootstrap sizes in ``rem``, BokehJS's widgets from
``--bokeh-font-size``, the explanations and words from ``--ftc-text-size``: see :data:`app.style.TEXT_STYLE`),
a wider sidebar, the event timeline's cells wrapped (its larger text scrolled sideways: a region the keyboard
cannot reach, WCAG 2.1.1), the header's title as large as outside the mode (its buttons keep in sight on a
1024 px projector), and the main area's columns (:data:`PRESENT_COLUMNS`)."""
PRESENT_COLUMNS = ".bk-panel-models-layout-Column { flex-basis: var(--ftc-column-basis, 0%) !important; }"
"""In the main area's FlexBox: each column as wide as ``--ftc-column-basis`` (one column, in presentation mode
below :data:`WIDE_ENOUGH`); put before :data:`app.style.NARROW_COLUMNS`, which wins on a narrow screen."""


def scaled_value(value: object, factor: float) -> object | None:
    """``value`` times ``factor`` (a number, or a CSS size such as ``"12pt"``); None if it is neither
    (a column name, a vectorised value)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return round(value * factor)            # an integer stays one (a legend's glyph width)
    if isinstance(value, float):
        return value * factor
    if isinstance(value, str) and (m := CSS_SIZE.match(value)):
        return f"{float(m.group(1)) * factor:.4g}{m.group(2)}"
    return None


class Scaled:
    """The sizes a page's plots have outside presentation mode, and their scaling.

    :meth:`show` sets every :data:`SCALED` property of the models given to its presentation size
    (``on``) or back to its own; a model met for the first time gives its sizes then, so models
    added later (a tab built when first shown, a pinned run's curves) are scaled the same way.
    """

    def __init__(self):
        self._own: dict[tuple[str, str], object] = {}      # (model id, property) -> its size outside the mode

    def show(self, roots: Iterable[Model], on: bool) -> None:
        """Every model of ``roots`` (and every model they refer to) at its presentation size if ``on``."""
        seen: set[str] = set()
        for root in roots:
            for model in root.references():
                if model.id in seen:
                    continue
                seen.add(model.id)
                names = model.properties()
                for name, factor in SCALED.items():
                    if name not in names:
                        continue
                    key = (model.id, name)
                    own = self._own.setdefault(key, getattr(model, name))
                    size = scaled_value(own, factor) if on else own
                    if size is not None and getattr(model, name) != size:
                        setattr(model, name, size)


def figures_of(view: pn.viewable.Viewable) -> list[Model]:
    """The Bokeh models that the panes of ``view`` (a view of :mod:`app.views`) show."""
    layout = view.__panel__() if isinstance(view, pn.viewable.Viewer) else view
    return [pane.object for pane in layout.select(pn.pane.Bokeh) if isinstance(pane.object, Model)]


class PageClass(pn.custom.JSComponent):
    """Puts the class ``ftc-present`` on the page's root element while :attr:`present` (draws nothing)."""

    present = param.Boolean(default=False, doc="Presentation mode is on.")

    _esm = """
    export function render({ model }) {
      const apply = () => document.documentElement.classList.toggle("ftc-present", model.present)
      model.on("present", apply)
      apply()
      return document.createElement("span")
    }"""

    def __init__(self, **params):
        params.setdefault("width", 0)
        params.setdefault("height", 0)
        params.setdefault("margin", 0)
        super().__init__(**params)
