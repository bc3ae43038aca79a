"""The class badge, the observed outcome, the event timeline and the message of a rejected change.

What the page says is derived here, in plain functions of a :class:`Result`
(:func:`verdict_words`, :func:`badge_text`, :func:`disagreement`,
:func:`timeline_rows`), so that tests can check the words against the data.
"""
from __future__ import annotations

import html
import math

import numpy as np
import panel as pn
import param

import ftc_core
from app.state import DashboardState, Result
from app.style import CLASS_COLORS, CLASS_SYMBOLS, INFEASIBLE, INFEASIBLE_COLOR, VERDICT_COLORS

BADGE_CSS = """
.ftc-badge {font-size: 1.35em; font-weight: 700; padding: 4px 12px; border-radius: 6px;
            color: #111; border: 2px solid #111; display: inline-block; margin-right: 8px;}
.ftc-outcome {font-size: 1.1em; font-weight: 600; padding: 3px 10px; border-radius: 6px;
              color: #111; border: 2px solid #111; display: inline-block;}
.ftc-disagree {font-size: 1.05em; font-weight: 600; margin-top: 4px; color: #a50026;}
.ftc-status {font-size: 0.98em; line-height: 1.5; margin-top: 4px;}
.ftc-timeline {border-collapse: collapse; font-size: 0.95em; margin-top: 4px;}
.ftc-timeline td, .ftc-timeline th {border: 1px solid #999; padding: 1px 6px; text-align: left;}
.ftc-timeline th {font-weight: 600;}
"""
FTC_OFF = "ftc off"


def _seconds(x: float | None) -> str:
    if x is None:
        return "–"
    return "∞ (unreachable)" if not math.isfinite(x) else f"{x:.2f} s"


def headline(result: Result) -> str:
    """What the badge is about: :data:`INFEASIBLE`, :data:`FTC_OFF`, or the run's fault class."""
    c = result.classification
    if not c.plan_feasible:
        return INFEASIBLE
    if not result.values["ftc"]:
        return FTC_OFF
    return c.fault_class


def badge_text(result: Result) -> str:
    """The prediction in words: infeasible plan, FTC off, no fault, or the class with its decisive
    replanning instant, and what replanning did."""
    c, v = result.classification, result.values
    kind = headline(result)
    if kind == INFEASIBLE:
        return (f"\u26A0 PLAN INFEASIBLE \u2014 even without a fault the transfer needs "
                f"T_f \u2265 {_seconds(c.T_min_fault_free)} (T_f = {v['Tf']:g} s)")
    if kind == FTC_OFF:
        seen = "no fault detected" if not c.detected else f"predicted with FTC: {c.fault_class}"
        return f"FTC OFF \u2014 faults are not compensated ({seen})"
    if kind == ftc_core.NO_FAULT:
        return f"{CLASS_SYMBOLS[kind]} NO FAULT DETECTED"
    text = f"{CLASS_SYMBOLS[kind]} {kind.upper()} (t_r = {c.t_r:.2f} s)"
    if not result.replanned:
        return text
    if not result.sim.replanned:
        return text + (" \u2014 no adaptation found" if kind == ftc_core.SEVERE
                       else " \u2014 plan kept, no adaptation needed")
    ref, orig = result.sim.ref, result.sim.ref_original
    if not np.allclose(ref.target, orig.target):
        return text + f" \u2014 replanned: new target ({ref.target[0]:.2f}, {ref.target[1]:.2f})"
    return text + f" \u2014 replanned: arrival {orig.arrival:.1f} s \u2192 {ref.arrival:.1f} s"


def verdict_words(result: Result) -> str:
    """The observed outcome in a few words, e.g. ``"observed: saturated, u' cut 35 % of the time"``."""
    o = result.outcome
    if o.verdict == ftc_core.TRACKED:
        return "observed: tracked"
    if o.verdict == ftc_core.SATURATED:
        share = f"{o.saturated_share:.0%}" if o.saturated_share >= 0.1 else f"{o.saturated_share:.1%}"
        return f"observed: saturated, u' cut {share} of the time"
    if o.final_error is not None:
        return f"observed: failed, target missed by {o.final_error:.2f}"
    return "observed: failed"


def disagreement(result: Result) -> str:
    """A sentence when the prediction and the observed outcome disagree, else ``""``."""
    o, kind = result.outcome, headline(result)
    good = kind in (ftc_core.ACCOMMODABLE, ftc_core.NO_FAULT) or (kind == ftc_core.DYNAMICALLY_SEVERE
                                                                   and result.sim.replanned)
    if good and o.verdict != ftc_core.TRACKED:
        return (f"The prediction ({kind}) and the run disagree: {o.reason}. The classes are predicted "
                f"from the nominal inputs u*; noise, estimation delay or transients can still cut u'.")
    if kind == ftc_core.SEVERE and o.verdict == ftc_core.TRACKED:
        return (f"Predicted severe, yet the run tracked: {o.reason}. The prediction keeps the margins "
                f"\u03b5 and the transfer time limits; the loop tolerated the fault all the same.")
    return ""


def _action(event, applied: bool) -> str:
    verb = "" if applied else "proposed: "
    if event.fault_class == ftc_core.ACCOMMODABLE:
        return "plan kept"
    if event.fault_class == ftc_core.DYNAMICALLY_SEVERE:
        return f"{verb}arrival postponed to {event.arrival:.1f} s"
    if event.new_target is not None:
        return f"{verb}new target ({event.new_target[0]:.2f}, {event.new_target[1]:.2f})"
    return f"no adaptation found ({event.note})" if event.note else "no adaptation found"


def timeline_rows(result: Result) -> list[dict]:
    """One row per detection event: times, amplitudes, class and the action taken (or proposed)."""
    c = result.classification
    applied = result.sim.replanned or result.replanned
    return [{"event": i + 1, "t_d": ev.t_d, "t_r": ev.t_r, "Fa_hat": tuple(float(a) for a in ev.Fa_hat),
             "class": ev.fault_class, "action": _action(ev, applied),
             "decisive": ev is c.decisive} for i, ev in enumerate(c.events)]


def timeline_html(result: Result) -> str:
    """The event timeline as a small table (empty when nothing was detected)."""
    rows = timeline_rows(result)
    if not rows:
        return ""
    head = ("<tr><th>fault event (★ decisive)</th><th>detected</th><th>t_r</th><th>F̂a (1, 2)</th><th>class</th>"
            "<th>action</th></tr>")
    body = "".join(
        f'<tr data-class="{html.escape(r["class"])}" data-decisive="{int(r["decisive"])}">'
        f'<td>{r["event"]}{" ★" if r["decisive"] else ""}</td><td>{r["t_d"]:.2f} s</td><td>{r["t_r"]:.2f} s</td>'
        f'<td>({r["Fa_hat"][0]:+.2f}, {r["Fa_hat"][1]:+.2f})</td>'
        f'<td style="background:{CLASS_COLORS[r["class"]]}">{html.escape(r["class"])}</td>'
        f'<td>{html.escape(r["action"])}</td></tr>' for r in rows)
    return f'<table class="ftc-timeline">{head}{body}</table>'


def status_text(result: Result) -> str:
    """One line: T_min, estimated faults, estimator delay and cutoff, run time, note."""
    c, v = result.classification, result.values
    parts = [f"<b>T_min</b> {_seconds(c.T_min)} (T_f = {v['Tf']:g} s, T_f,max = {v['Tf_max']:g} s)",
             f"<b>F̂a</b> ({c.Fa_hat[0]:+.3f}, {c.Fa_hat[1]:+.3f})",
             f"<b>estimator</b> delay {result.delay * 1e3:.0f} ms, cutoff {result.cutoff:.1f} Hz",
             f"<b>run</b> {result.run_time * 1e3:.0f} ms"]
    if c.note:
        parts.append(f"<b>note</b> {html.escape(c.note)}")
    return " &nbsp;·&nbsp; ".join(parts)


class StatusView(pn.viewable.Viewer):
    """Badge (colour, symbol and words), observed outcome, disagreement, event timeline, status line,
    and the message of a rejected change."""

    state = param.ClassSelector(class_=DashboardState)

    def __init__(self, **params):
        super().__init__(**params)
        self.badge = pn.pane.HTML("", stylesheets=[BADGE_CSS], margin=(2, 10), sizing_mode="stretch_width")
        self.alert = pn.pane.Alert("", alert_type="danger", visible=False, sizing_mode="stretch_width",
                                   css_classes=["ftc-message"], margin=(2, 10))
        self._layout = pn.Column(self.alert, self.badge, sizing_mode="stretch_width")
        self.refresh()
        self.show_message()

    @param.depends("state.result", watch=True)
    def refresh(self) -> None:
        """Badge, outcome, timeline and status line of the current result."""
        result = self.state.result
        if result is None:
            return
        kind = headline(result)
        color = INFEASIBLE_COLOR if kind in (INFEASIBLE, FTC_OFF) else CLASS_COLORS[kind]
        verdict = result.outcome.verdict
        note = disagreement(result)
        self.badge.object = (
            f'<span class="ftc-badge" data-class="{html.escape(kind)}" style="background:{color}">'
            f'{html.escape(badge_text(result))}</span>'
            f'<span class="ftc-outcome" data-verdict="{verdict}" title="{html.escape(result.outcome.reason)}" '
            f'style="background:{VERDICT_COLORS[verdict]}">{html.escape(verdict_words(result))}</span>'
            + (f'<div class="ftc-disagree">{html.escape(note)}</div>' if note else "")
            + timeline_html(result)
            + f'<div class="ftc-status">{status_text(result)}</div>')

    @param.depends("state.message", watch=True)
    def show_message(self) -> None:
        """Show why the last change was not applied; hide when it was."""
        self.alert.object = html.escape(self.state.message)
        self.alert.visible = bool(self.state.message)

    def __panel__(self):
        return self._layout
