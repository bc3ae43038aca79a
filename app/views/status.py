"""The class badge, the status line and the message of a rejected change."""
from __future__ import annotations

import html
import math

import panel as pn
import param

import ftc_core
from app.state import DashboardState, Result
from app.style import CLASS_COLORS, CLASS_SYMBOLS

BADGE_CSS = """
.ftc-badge {font-size: 1.45em; font-weight: 700; padding: 6px 14px; border-radius: 6px;
            color: #111; border: 2px solid #111; display: inline-block;}
.ftc-status {font-size: 1.1em; line-height: 1.6; margin-top: 6px;}
"""


def _seconds(x: float | None) -> str:
    if x is None:
        return "–"
    return "∞ (unreachable)" if not math.isfinite(x) else f"{x:.2f} s"


def badge_text(result: Result) -> str:
    """Class of the fault and, once replanned, what replanning did."""
    c = result.classification
    text = f"{CLASS_SYMBOLS[c.fault_class]} {c.fault_class.upper()}"
    if not c.detected:
        text += " \u2014 no fault detected"
    if not result.replanned:
        return text
    if not result.sim.replanned:
        return text + (" \u2014 no adaptation found" if c.fault_class == ftc_core.SEVERE
                       else " \u2014 plan kept, no adaptation needed")
    if c.new_target is not None:
        return text + f" \u2014 replanned: new target ({c.new_target[0]:.2f}, {c.new_target[1]:.2f})"
    return text + (f" \u2014 replanned: arrival {result.sim.ref_original.arrival:.1f} s "
                   f"\u2192 {result.sim.ref.arrival:.1f} s")


def status_text(result: Result) -> str:
    """One line: class, T_min, estimator delay and cutoff, run time."""
    c, v = result.classification, result.values
    parts = [f"<b>class</b> {html.escape(c.fault_class)} ({c.mode})",
             f"<b>T_min</b> {_seconds(c.T_min)} (T_f = {v['Tf']:g} s, T_f,max = {v['Tf_max']:g} s)"]
    if c.t_r is not None:
        parts.append(f"<b>t_r</b> {c.t_r:.2f} s")
    parts += [f"<b>F̂a</b> ({c.Fa_hat[0]:+.3f}, {c.Fa_hat[1]:+.3f})",
              f"<b>estimator</b> delay {result.delay * 1e3:.0f} ms, cutoff {result.cutoff:.1f} Hz",
              f"<b>run</b> {result.run_time * 1e3:.0f} ms"]
    if c.note:
        parts.append(f"<b>note</b> {html.escape(c.note)}")
    return " &nbsp;·&nbsp; ".join(parts)


class StatusView(pn.viewable.Viewer):
    """Badge (colour, symbol and words) with the status line below it, and the message of a
    rejected change."""

    state = param.ClassSelector(class_=DashboardState)

    def __init__(self, **params):
        super().__init__(**params)
        self.badge = pn.pane.HTML("", stylesheets=[BADGE_CSS], margin=(5, 10), sizing_mode="stretch_width")
        self.alert = pn.pane.Alert("", alert_type="danger", visible=False, sizing_mode="stretch_width",
                                   css_classes=["ftc-message"])
        self._layout = pn.Column(self.alert, self.badge, sizing_mode="stretch_width")
        self.refresh()
        self.show_message()

    @param.depends("state.result", watch=True)
    def refresh(self) -> None:
        """Badge and status line of the current result."""
        result = self.state.result
        if result is None:
            return
        cls = result.classification.fault_class
        self.badge.object = (f'<span class="ftc-badge" data-class="{html.escape(cls)}" '
                             f'style="background:{CLASS_COLORS[cls]}">{html.escape(badge_text(result))}</span>'
                             f'<div class="ftc-status">{status_text(result)}</div>')

    @param.depends("state.message", watch=True)
    def show_message(self) -> None:
        """Show why the last change was not applied; hide when it was."""
        self.alert.object = html.escape(self.state.message)
        self.alert.visible = bool(self.state.message)

    def __panel__(self):
        return self._layout
