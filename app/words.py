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
        error = f", target error {o.final_error:.2g}" if o.final_error is not None else ""   # on the chip, not a tooltip
        return "observed: tracked" + error + (f" ({', '.join(touched)}, under one window)" if touched else "")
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
        # what went wrong first: the outcome's reason is "<target>; <saturation>", and a saturated run
        # may well have reached its target
        target, _, cut = o.reason.partition("; ")
        said = f"{cut}; {target}" if o.verdict == ftc_core.SATURATED and cut else o.reason
        return (f"The prediction ({kind}) and the run disagree: the run {o.verdict} ({said}). The classes are "
                f"predicted from the nominal inputs u*; noise, estimation delay or transients can still cut u'.")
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


# -- the plots in words (their text alternatives) and what the live region announces ----------------

SETTLED_SHARE = 0.2
"""The share of a run at its end whose largest tracking error sets the band a settled output keeps."""
MAX_SPANS = 3
"""How many intervals of a cut input a sentence lists before it counts the rest."""


def settled(t: np.ndarray, e: np.ndarray) -> tuple[float, float]:
    """``(t_s, band)``: from ``t_s`` on, ``|e| <= band``, where ``band`` is at most twice the largest
    ``|e|`` of the run's last :data:`SETTLED_SHARE` (the earliest such ``t_s``)."""
    e = np.abs(e)
    tail = e[int(len(e) * (1 - SETTLED_SHARE)):]
    limit = 2 * float(tail.max()) if tail.size else 0.0
    above = np.flatnonzero(e > limit)
    k = 0 if above.size == 0 else min(above[-1] + 1, len(e) - 1)
    return float(t[k]), float(e[k:].max())


def spans(t: np.ndarray, mask: np.ndarray, Ts: float, gap: float = 0.0) -> list[tuple[float, float]]:
    """The intervals ``[start, end]`` of ``t`` where ``mask`` holds (samples ``Ts`` apart), those less
    than ``gap`` apart joined (a cut that noise interrupts for a few samples is one cut)."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    joined: list[tuple[float, float]] = []
    for a, b in zip(starts, ends):
        start, end = float(t[a]), float(t[b]) + Ts
        if joined and start - joined[-1][1] < gap:
            joined[-1] = (joined[-1][0], end)
        else:
            joined.append((start, end))
    return joined


def _up(x: float, digits: int = 2) -> str:
    """``x >= 0`` to ``digits`` significant digits, rounded up (a band said is a band kept)."""
    if x <= 0 or not math.isfinite(x):
        return f"{x:g}"
    scale = 10 ** (math.floor(math.log10(x)) - digits + 1)
    return f"{math.ceil(x / scale - 1e-9) * scale:.{max(0, -int(math.floor(math.log10(scale))))}f}"


def _signed(x: float) -> str:
    """``x`` with its sign and two decimals, never ``-0.00``."""
    return f"{round(float(x), 2) + 0.0:+.2f}"


def _span_words(found: list[tuple[float, float]]) -> str:
    shown = ", ".join(f"at {a:.2f} s" if b - a < 0.01 else f"from {a:.2f} to {b:.2f} s" for a, b in found[:MAX_SPANS])
    more = len(found) - MAX_SPANS
    return shown + (f" and {more} more time{'s' if more > 1 else ''}" if more > 0 else "")


def _stopped(sim) -> str:
    return f" The run diverged at {sim.diverged_at:.2f} s ({sim.reason}); the plots stop there." \
        if sim.status != "ok" else ""


def outputs_description(result: Result) -> str:
    """The outputs plot in words, e.g. ``"F1 follows the reference to within 0.004 after 5.1 s ..."``."""
    sim = result.sim
    if sim.t.size < 2:
        return "Outputs F1, F2: no samples to describe." + _stopped(sim)
    parts = []
    for i in range(2):
        e = sim.tracking_error[:, i]
        t_s, band = settled(sim.t, e)
        k = int(np.argmax(np.abs(e)))
        gap = f"(largest gap {abs(e[k]):.2g} at {sim.t[k]:.1f} s)"
        after = math.ceil(t_s * 10 - 1e-9) / 10          # said to 0.1 s, never before it holds
        parts.append(f"F{i + 1} stays within {_up(band)} of the reference {gap}" if t_s <= sim.t[0] else
                     f"F{i + 1} follows the reference to within {_up(band)} after {after:.1f} s {gap}")
    return "Outputs: " + "; ".join(parts) + "." + _stopped(sim)


def inputs_description(result: Result) -> str:
    """The inputs plot in words: where each free input ``u'`` is cut by its limit ``±S``, and, after a
    diverged run, what leaves the plot's readable scale (:func:`off_scale_words`)."""
    sim, Ts, T_win = result.sim, result.values["Ts"], result.values["T_win"]
    if sim.t.size == 0:
        return "Inputs u1, u2: no samples to describe." + _stopped(sim)
    parts = []
    for i in range(2):
        S = sim.params[f"S{i + 1}"]
        found = spans(sim.t, np.abs(sim.u_free[:, i]) > S, Ts, gap=T_win)
        parts.append(f"u{i + 1}\u2032 is cut by its limit \u00b1{S:g} " + _span_words(found) if found
                     else f"u{i + 1}\u2032 stays within \u00b1{S:g}")
    off = off_scale_words(result)
    return "Inputs: " + "; ".join(parts) + "." + _stopped(sim) + (f" {off}" if off else "")


DIVERGED_SCALE = 3.0
"""After a diverged run the inputs plot spans at most this many times the larger limit ``max(S1, S2)``:
the free inputs' last samples before the divergence (thousands) would flatten everything before them."""


def inputs_scale(result: Result) -> float | None:
    """The half-height of the inputs plot's readable scale, ``DIVERGED_SCALE * max(S1, S2)``, for a
    diverged run whose free inputs ``u'`` leave it; ``None`` otherwise (every curve is then in view)."""
    sim = result.sim
    if sim.status == "ok" or sim.t.size == 0:
        return None
    bound = DIVERGED_SCALE * max(sim.params["S1"], sim.params["S2"])
    return bound if float(np.nanmax(np.abs(sim.u_free))) > bound else None


def off_scale(result: Result) -> list[tuple[int, float, float, float]]:
    """``(i, t_out, t_peak, peak)`` per free input ``u_i'`` beyond :func:`inputs_scale`: the first time
    it leaves the scale, and its largest value (with its sign) and when; empty if nothing leaves it."""
    bound, sim = inputs_scale(result), result.sim
    if bound is None:
        return []
    found = []
    for i in range(2):
        a = np.abs(sim.u_free[:, i])
        out = np.flatnonzero(a > bound)
        if out.size:
            k = int(np.nanargmax(a))
            found.append((i + 1, float(sim.t[out[0]]), float(sim.t[k]), float(sim.u_free[k, i])))
    return found


def off_scale_label(result: Result) -> str:
    """The inputs plot's own words for :func:`off_scale_words`, a line per input for a label in the
    plot's corner: ``"scale ±3, beyond it:\nu2′ from 5.19 s (up to 4 688)"``; ``""`` if nothing leaves it."""
    found = off_scale(result)
    if not found:
        return ""
    beyond = "".join(f"\nu{i}\u2032 from {t_out:.2f} s (up to {_grouped(peak)})" for i, t_out, _, peak in found)
    return f"scale \u00b1{inputs_scale(result):g}, beyond it:{beyond}"


def _grouped(x: float) -> str:
    """``x`` rounded to a whole number, its thousands set apart by a space: ``-4 688``."""
    return f"{x:,.0f}".replace(",", " ")


def off_scale_words(result: Result) -> str:
    """What the inputs plot leaves out of its readable scale after a diverged run, e.g. ``"Shown on
    ±3 (3 × the larger limit) up to the divergence: u2′ leaves it at 5.19 s, up to 4 688 at 8.43 s."``; ``""`` if nothing."""
    found = off_scale(result)
    if not found:
        return ""
    bound = inputs_scale(result)
    left = "; ".join(f"u{i}\u2032 leaves it at {t_out:.2f} s, up to {_grouped(peak)} at {t_peak:.2f} s"
                     for i, t_out, t_peak, peak in found)
    return f"Shown on \u00b1{bound:g} ({DIVERGED_SCALE:g} \u00d7 the larger limit) up to the divergence: {left}."


def faults_description(result: Result) -> str:
    """The faults plot in words: each true fault's step and where its estimate ends."""
    sim = result.sim
    if sim.t.size == 0:
        return "Faults: no samples to describe." + _stopped(sim)
    parts = []
    for i in range(2):
        true, estimate = sim.fault[:, i], sim.fault_estimate[:, i]
        on = np.flatnonzero(true != 0)
        step = f"{_signed(true[on[0]])} from {sim.t[on[0]]:.1f} s" if on.size else "none"
        parts.append(f"fault {i + 1}: {step}, estimated {_signed(estimate[-1])} at {sim.t[-1]:.1f} s")
    return "Faults: " + "; ".join(parts) + "." + _stopped(sim)


HIDDEN_WORDS = {"class": "the target's class is hidden until the lecturer reveals it (vote first)",
                "run": "the run is hidden until the lecturer reveals it (vote first): only the reference and "
                       "the limits are drawn"}
"""What a described plot says instead of the answer while the class votes (lecture mode's polls)."""


def regions_description(result: Result, hidden: str = "") -> str:
    """The reachable regions in words: the target, and the badge's class and action (its own words);
    ``hidden`` (a poll's question): not the class, which the class votes on."""
    v = result.values
    return (f"Reachable regions: target ({v['F1_target']:.2f}, {v['F2_target']:.2f}); "
            f"{HIDDEN_WORDS['class'] if hidden else badge_text(result)}.")


def announcement(result: Result, hidden: str = "") -> str:
    """What the page's polite live region says after a change: the badge, then the observed outcome;
    ``hidden`` (a poll's question): neither, while the class votes on them."""
    if hidden:
        return f"Vote first: {HIDDEN_WORDS[hidden]}."
    return f"{badge_text(result)}. {verdict_words(result)}."
