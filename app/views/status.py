"""The class badge, the observed outcome, the event timeline and the message of a rejected change."""
from __future__ import annotations

import html
from functools import partial

import panel as pn
import param
from bokeh.models import CustomJS, Div

from ..compute import Result
from ..shared import DERIVED
from ..state import DashboardState
from ..style import CLASS_TINTS, DISAGREE_COLORS, HIDDEN, OFF_TINT, TEXT_ON_TINT, VERDICT_COLORS
from ..widgets import HTML, Alert
from ..words import (FTC_OFF, announcement, badge_text, disagreement, headline, timeline_rows, transfer_words,
                     verdict_words)
from .sources import set_changed

BADGE_CSS = """
.ftc-badge {font-size: 1.35em; font-weight: 700; padding: 4px 12px; border-radius: 6px;
            color: #111; border: 2px solid #111; display: inline-block; margin-right: 8px; max-width: 100%;}
.ftc-outcome {font-size: 1.1em; font-weight: 600; padding: 3px 10px; border-radius: 6px;
              color: #111; border: 2px solid #111; display: inline-block;}
.ftc-disagree {font-size: 1.05em; font-weight: 600; margin-top: 4px;}
.ftc-status {font-size: 0.9em; line-height: 1.4; margin-top: 3px;}
.ftc-timeline {border-collapse: collapse; font-size: 0.92em; margin-top: 4px; display: block; max-width: 100%;
               overflow-x: auto;}
.ftc-timeline td {white-space: var(--ftc-timeline-wrap, nowrap);}
.ftc-timeline td:last-child {white-space: normal;}
.ftc-timeline td, .ftc-timeline th {border: 1px solid #999; padding: 1px 6px; text-align: left;}
.ftc-timeline th {font-weight: 600;}
"""


HIDDEN_BADGE = {"class": "? WHICH CLASS? \u2014 vote first: the class is shown once the lecturer reveals it",
                "run": "? WHAT WILL THE RUN DO? \u2014 vote first: the run is shown once the lecturer reveals it"}


# a polite live region in the page's own document (not in a shadow root that a redraw replaces): it gets
# the announcement's text each time the server changes it
LIVE_JS = """
let live = document.getElementById("ftc-live");
if (live === null) {
  live = document.createElement("div");
  live.id = "ftc-live";
  live.setAttribute("role", "status");
  live.setAttribute("aria-live", "polite");
  Object.assign(live.style, {position: "absolute", width: "1px", height: "1px", overflow: "hidden",
                             clip: "rect(0 0 0 0)", whiteSpace: "nowrap"});
  document.body.append(live);
}
live.textContent = cb_obj.text;"""


def timeline_html(result: Result, hidden: bool = False) -> str:
    """The event timeline as a small table (empty when nothing was detected); ``hidden``: its
    classes and actions are not shown (the class votes on them)."""
    rows = timeline_rows(result)
    if not rows:
        return ""
    head = "<tr><th>event</th><th>detected → t_r</th><th>F̂a</th><th>class</th><th>action</th></tr>"
    body = "".join(
        f'<tr data-class="{html.escape(HIDDEN if hidden else r["class"])}" data-decisive="{int(r["decisive"])}">'
        f'<td>{r["event"]}{" ★ decisive" if r["decisive"] and not hidden else ""}</td>'
        f'<td>{r["t_d"]:.2f} → {r["t_r"]:.2f} s</td><td>({r["Fa_hat"][0]:+.2f}, {r["Fa_hat"][1]:+.2f})</td>'
        + (f'<td>{HIDDEN}</td><td>{HIDDEN}</td></tr>' if hidden else
           f'<td style="background:{CLASS_TINTS[r["class"]]};color:{TEXT_ON_TINT}">{html.escape(r["class"])}</td>'
           f'<td>{html.escape(r["action"])}</td></tr>') for r in rows)
    return f'<table class="ftc-timeline">{head}{body}</table>'


def shown_html(result: Result) -> tuple[str, str, str]:
    """The badge, the outcome, the disagreement, the timeline and the status line of ``result`` as HTML,
    before and after the page's count of results shown (its badge's ``data-results``), and what the live
    region says of it."""
    kind = headline(result)
    color = OFF_TINT if kind == FTC_OFF else CLASS_TINTS[kind]
    verdict = result.outcome.verdict
    note = disagreement(result)
    before = f'<span class="ftc-badge" data-class="{html.escape(kind)}" data-results="'
    after = (f'" style="background:{color}">'
             f'{html.escape(badge_text(result))}</span>'
             f'<span class="ftc-outcome" data-verdict="{verdict}" title="{html.escape(result.outcome.reason)}" '
             f'style="background:{VERDICT_COLORS[verdict]}">{html.escape(verdict_words(result))}</span>'
             + (f'<div class="ftc-disagree">{html.escape(note)}</div>' if note else "")
             + timeline_html(result)
             + f'<div class="ftc-status">{status_text(result)}</div>')
    return before, after, announcement(result)


def status_text(result: Result) -> str:
    """One line: what the faults leave of the transfer, estimated faults, estimator delay and
    cutoff, run time, note."""
    c, v = result.classification, result.values
    parts = [transfer_words(result),
             f"<b>F̂a</b> ({c.Fa_hat[0]:+.3f}, {c.Fa_hat[1]:+.3f})",
             f"<b>estimator</b> {html.escape(v['estimator'])}"
             + ("" if result.delay != result.delay else
                f", delay {result.delay * 1e3:.0f} ms, cutoff {result.cutoff:.1f} Hz"),
             f"<b>run</b> {result.run_time * 1e3:.0f} ms"]
    if c.note:
        parts.append(f"<b>note</b> {html.escape(c.note)}")
    return " &nbsp;·&nbsp; ".join(parts)


class StatusView(pn.viewable.Viewer):
    """Badge (colour, symbol and words), observed outcome, disagreement, event timeline, status line,
    and the message of a rejected change.

    The badge also carries ``data-results``: how many complete results (with their regions) this
    page has received, so that a reader of the page, such as the browser tests, can tell when the
    answer to a change is fully drawn.
    """

    state = param.ClassSelector(class_=DashboardState)

    def __init__(self, **params):
        super().__init__(**params)
        disagree = f".ftc-disagree {{color: {DISAGREE_COLORS.get(pn.config.theme, DISAGREE_COLORS['default'])};}}"
        self.badge = HTML("", stylesheets=[BADGE_CSS, disagree], margin=(2, 10), sizing_mode="stretch_width")
        self.alert = Alert("", alert_type="danger", visible=False, sizing_mode="stretch_width",
                           css_classes=["ftc-message"], margin=(2, 10))
        self.announce = Div(text="", visible=False, name="ftc_announce")   # read out by the live region
        self.announce.js_on_change("text", CustomJS(code=LIVE_JS))
        self._layout = pn.Column(self.alert, self.badge, pn.pane.Bokeh(self.announce, visible=False),
                                 sizing_mode="stretch_width")
        self._shown = 0
        self.refresh()
        self.show_message()

    @param.depends("state.result", watch=True)
    def refresh(self) -> None:
        """Badge, outcome, timeline and status line of the current result."""
        result = self.state.result
        if result is None:
            return
        self._shown += result.complete
        self._draw()

    @param.depends("state.hidden", watch=True)
    def _draw(self) -> None:
        """The badge and what follows it, or while the class votes (``state.hidden``) a badge that says
        so, the timeline without its classes and actions (without the run's events, for a vote on the
        run), and neither the outcome, the disagreement nor the status line."""
        result, hidden = self.state.result, self.state.hidden
        if result is None:
            return
        if hidden:
            self.badge.object = (
                f'<span class="ftc-badge" data-class="{HIDDEN}" data-results="{self._shown}" '
                f'style="background:{OFF_TINT}">{html.escape(HIDDEN_BADGE[hidden])}</span>'
                + (timeline_html(result, hidden=True) if hidden == "class" else ""))
            set_changed(self.announce, text=announcement(result, hidden))
            return
        # the same on every page showing this result but the page's count: made once (app.shared.DERIVED)
        before, after, spoken = DERIVED.get(result, "status", partial(shown_html, result))
        self.badge.object = f"{before}{self._shown}{after}"
        set_changed(self.announce, text=spoken)

    @param.depends("state.message", watch=True)
    def show_message(self) -> None:
        """Show why the last change was not applied; hide when it was."""
        self.alert.object = html.escape(self.state.message)
        self.alert.visible = bool(self.state.message)

    def __panel__(self):
        return self._layout
