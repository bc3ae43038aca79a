"""What the page says about a run, as plain functions of a :class:`app.compute.Result`.

The badge, the observed outcome, the disagreement sentence, the event
timeline and the status line's transfer words are derived here, so that the
words can be tested against the data and the CSV export says the same as the
page.
"""
from __future__ import annotations

import math

import numpy as np

import ftc_core
from ftc_core.replanning import REPLAN_MARGIN

from .compute import Result
from .style import CLASS_SYMBOLS, INFEASIBLE

FTC_OFF = "ftc off"


def seconds(x: float | None) -> str:
    """A time in seconds for the page; infinite means unreachable."""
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
        return (f"{CLASS_SYMBOLS[kind]} PLAN INFEASIBLE \u2014 even without a fault the transfer needs "
                f"T_f \u2265 {seconds(c.T_min_fault_free)} (T_f = {v['Tf']:g} s)")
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


def transfer_words(result: Result) -> str:
    """What the faults leave of the transfer time, beside the fault-free ``T_min``.

    A plan that still fits is *kept*: its ``T_min`` online is then the planned
    ``T_f`` itself, not a smaller minimal time, and is not called one. A plan
    that does not fit even without a fault, or a run without compensation, is
    said to be so instead: no plan is "kept" there.
    """
    c, v = result.classification, result.values
    limits = f"(T_f = {v['Tf']:g} s, T_f,max = {v['Tf_max']:g} s)"
    free = seconds(c.T_min_fault_free)
    if not c.plan_feasible:
        return f"<b>plan infeasible</b>: <b>T_min</b> {free} without faults &gt; T_f {limits}"
    if not v["ftc"]:
        seen = "no fault detected" if not c.detected else "the faults are not compensated"
        return f"<b>FTC off</b>: {seen}; <b>T_min</b> {free} without faults {limits}"
    if not c.detected:
        return f"<b>no fault</b> detected; <b>T_min</b> {free} {limits}"
    if c.fault_class == ftc_core.ACCOMMODABLE:             # as the timeline's "plan kept"
        return f"<b>plan kept</b> with the faults, arrival {c.arrival:.2f} s; <b>T_min</b> {free} without {limits}"
    if c.fault_class == ftc_core.DYNAMICALLY_SEVERE:       # T_min counts from t_start; the plan keeps a margin
        plan = "the adapted plan" if result.sim.replanned else "the proposed plan"
        return (f"<b>T_min</b> {seconds(c.T_min)} with the faults (arrival ≥ "
                f"{v['t_start'] + c.T_min:.2f} s from t_start = {v['t_start']:g} s; {plan} keeps a "
                f"{REPLAN_MARGIN:.0%} margin: arrival {c.arrival:.2f} s), {free} without {limits}")
    return f"<b>T_min</b> {seconds(c.T_min)} with the faults, {free} without {limits}"


def cut_samples(sim) -> tuple[int, int]:
    """Samples of ``sim`` where ``u1'``, ``u2'`` lie beyond their limits ``±S1``, ``±S2``."""
    S = np.array([sim.params["S1"], sim.params["S2"]])
    outside = np.abs(sim.u_free) > S
    return int(outside[:, 0].sum()), int(outside[:, 1].sum())


def verdict_words(result: Result) -> str:
    """The observed outcome in a few words, e.g. ``"observed: saturated, u' cut 35 % of the time"``;
    for a run that diverged, ``"FAILED — diverged at t = 8.44 s: F1 reached 0 ..."``."""
    o, sim = result.outcome, result.sim
    if sim.status != "ok":
        return f"FAILED — diverged at t = {sim.diverged_at:.2f} s: {sim.reason}"
    if o.verdict == ftc_core.TRACKED:
        touched = [f"u{i + 1}' beyond ±S{i + 1} on {n} sample{'s' if n > 1 else ''}"
                   for i, n in enumerate(cut_samples(sim)) if n]
        return "observed: tracked" + (f" ({', '.join(touched)}, under one window)" if touched else "")
    if o.verdict == ftc_core.SATURATED:
        share = f"{o.saturated_share:.0%}" if o.saturated_share >= 0.1 else f"{o.saturated_share:.1%}"
        return f"observed: saturated, u' cut {share} of the time"
    if o.final_error is not None:
        return f"observed: failed, target missed by {o.final_error:.2f}"
    return "observed: failed"


def comparison_words(result: Result | None) -> str:
    """What the replanning comparison (Fig. 7) shows of ``result``: where each free input of the
    replanned and of the original plan leaves its limits (``None``: nothing replanned yet)."""
    legend = "Dashed: the free inputs of the original plan; solid: of the adapted one; dotted: the limits."
    if result is None or not result.replanned:
        return f"**With vs. without replanning** (Fig. 7), filled by *Apply replanning*. {legend}"
    head = f"**With vs. without replanning** (Fig. 7). {legend} "
    if not result.sim.replanned:
        return head + "No adaptation was applied: both follow the original plan."
    Ts = result.values["Ts"]
    mine, theirs = cut_samples(result.sim), cut_samples(result.unadapted)
    if not any(mine):
        if any(theirs):
            return head + ("Replanning keeps *u'* inside the limits, where the original plan leaves them for "
                           + _durations(theirs, Ts) + ".")
        return head + "Neither plan's *u'* leaves the limits."
    effect = ("replanning shortens the cut, it does not remove it" if sum(mine) < sum(theirs)
              else "replanning does not shorten the cut")
    return head + (f"*u'* outside the limits: replanned {_durations(mine, Ts)}; original plan "
                   f"{_durations(theirs, Ts) if any(theirs) else 'never'} ({effect}).")


def _durations(counts: tuple[int, int], Ts: float) -> str:
    """``"u1' 2.5 s and u2' 0.009 s"``: how long each input is cut, from its counts of samples."""
    return " and ".join(f"u{i + 1}' {n * Ts:.3g} s" for i, n in enumerate(counts) if n)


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


def _action(event, applied: bool, result: Result) -> str:
    c, v = result.classification, result.values
    if not v["ftc"]:
        return "none: FTC off, the fault is not compensated"
    verb = "" if applied else "proposed: "
    if event.fault_class == ftc_core.ACCOMMODABLE:
        if not c.plan_feasible:
            return "kept; infeasible without faults too"          # as the badge says, with its T_min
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
             "class": ev.fault_class, "action": _action(ev, applied, result),
             "decisive": ev is c.decisive} for i, ev in enumerate(c.events)]
