"""The plots in words and the live region's announcement, against the data and the badge (issue 33):
several faults, an infeasible plan, FTC off, a diverged run."""
from __future__ import annotations

import re

import numpy as np
import pytest

import ftc_core
from app.presets import PRESETS
from app.state import DashboardState
from app.words import (announcement, badge_text, cut_samples, disagreement, faults_description, headline,
                       inputs_description,
                       outputs_description, regions_description, settled, spans, verdict_words)


def result(**values):
    state = DashboardState()
    assert state.update(**values), state.message
    return state.result


@pytest.fixture(scope="module")
def cases():
    return {"two faults": result(fa2=0.3, ta2=3.0, fa1=0.1, ta1=12.0),
            "infeasible": result(Tf=3.0),
            "ftc off": result(ftc=False, fa1=0.3, ta1=4.0),
            "diverged": result(fa2=0.5, ta2=3.0, fa1=0.1, ta1=12.0)}


def test_settled_finds_the_band_an_error_keeps_and_when():
    t = np.arange(0, 10, 0.01)
    e = np.where(t < 4, 1.0, 0.01 * np.sin(t))          # a transient, then a small band
    t_s, band = settled(t, e)
    assert t_s == pytest.approx(4.0, abs=0.011)
    assert band <= 0.01 + 1e-12 and np.all(np.abs(e[t >= t_s]) <= band)
    assert settled(t, np.full_like(t, 0.5)) == (0.0, 0.5)     # never off: from the start


def test_spans_join_what_less_than_a_gap_separates():
    t = np.arange(10) * 0.1
    mask = np.array([0, 1, 1, 0, 1, 0, 0, 0, 1, 1], bool)
    flat = lambda found: [x for span in found for x in span]                     # noqa: E731
    assert flat(spans(t, mask, 0.1)) == pytest.approx([0.1, 0.3, 0.4, 0.5, 0.8, 1.0])
    assert flat(spans(t, mask, 0.1, gap=0.15)) == pytest.approx([0.1, 0.5, 0.8, 1.0])
    assert spans(t, np.zeros(10, bool), 0.1) == []


def test_the_outputs_sentence_claims_a_band_the_run_keeps(cases):
    for name, r in cases.items():
        text = outputs_description(r)
        for i, m in enumerate(re.finditer(r"F(\d) (?:follows the reference to within|stays within) ([\d.e-]+)"
                                          r"(?: of the reference)?(?: after ([\d.]+) s)?", text)):
            e = np.abs(r.sim.tracking_error[:, int(m.group(1)) - 1])
            after = float(m.group(3) or 0.0)
            kept = e[r.sim.t >= after].max()                   # time and band rounded the safe way
            assert kept <= float(m.group(2)) + 1e-12, (name, text)
        assert i == 1, (name, text)                                   # both outputs are described


def test_the_inputs_sentence_says_a_cut_where_the_samples_are_cut(cases):
    for name, r in cases.items():
        text = inputs_description(r)
        for i, n in enumerate(cut_samples(r.sim)):
            said = f"u{i + 1}\u2032 is cut by its limit" in text
            assert said == (n > 0), (name, text)
            assert (f"u{i + 1}\u2032 stays within" in text) == (n == 0), (name, text)


def test_two_faults_are_each_described_with_their_steps(cases):
    text = faults_description(cases["two faults"])
    assert "fault 1: +0.10 from 12.0 s" in text and "fault 2: +0.30 from 3.0 s" in text
    assert "cut by its limit \u00b10.6 " in inputs_description(cases["two faults"])


def test_the_regions_and_the_live_region_say_what_the_badge_says(cases):
    for name, r in cases.items():
        assert badge_text(r) in regions_description(r), name
        said = announcement(r)
        assert said.startswith(badge_text(r)) and verdict_words(r) in said, name
    assert headline(cases["infeasible"]) == "plan infeasible" and "PLAN INFEASIBLE" in announcement(cases["infeasible"])
    assert announcement(cases["ftc off"]).startswith("FTC OFF")
    assert "failed" in announcement(cases["ftc off"])


def test_a_diverged_run_is_said_to_stop_in_every_plot(cases):
    r = cases["diverged"]
    assert r.sim.status != "ok" and r.outcome.verdict == ftc_core.FAILED
    for describe in (outputs_description, inputs_description, faults_description):
        assert f"The run diverged at {r.sim.diverged_at:.2f} s" in describe(r)
    assert "fault 1: none" in faults_description(r)            # its step (12 s) came after the end
    assert "diverged" not in outputs_description(cases["two faults"])


def test_the_disagreement_leads_with_what_went_wrong():
    # accommodable for u*, yet noise of 0.05 cuts u': the sentence says "saturated" before "reached the target"
    r = result(noise=0.05)
    text = disagreement(r)
    assert r.outcome.verdict == ftc_core.SATURATED and "reached the target" in r.outcome.reason
    assert text.startswith("The prediction (accommodable) and the run disagree: the run saturated (u2' left \u00b1S")
    assert text.index("left \u00b1S") < text.index("reached the target")


def test_the_chip_says_the_error_of_a_tracked_run_and_of_ftc_off():
    # exercise 6 of the lecturer's guide: the compensated error beside the uncompensated one, in words
    on = result(**PRESETS["figs_1_3"].values)
    assert on.outcome.verdict == ftc_core.TRACKED
    assert f"observed: tracked, target error {on.outcome.final_error:.2g}" in verdict_words(on)
    assert on.outcome.final_error == pytest.approx(0.0045, abs=0.0005)
    assert "missed by 0.30" in verdict_words(result(**{**PRESETS["figs_1_3"].values, "ftc": False}))


def test_a_diverged_runs_inputs_keep_a_readable_scale_and_say_what_leaves_it(cases):
    # issue 33, "also seen": u2' reached 4 688 in the last samples and the axis ran to +-5 000, so the
    # limits (+-1, +-0.6) and everything before the divergence were a flat line
    from bokeh.models import Range1d

    from app.views.timeseries import InputsView
    from app.words import DIVERGED_SCALE, inputs_scale, off_scale, off_scale_label

    r = cases["diverged"]
    sim, S = r.sim, max(r.values["S1"], r.values["S2"])
    bound = inputs_scale(r)
    assert bound == DIVERGED_SCALE * S and np.abs(sim.u_free).max() > 100 * S          # the case of the issue
    found = off_scale(r)
    assert [i for i, *_ in found] == [i + 1 for i in range(2) if np.abs(sim.u_free[:, i]).max() > bound]
    for i, t_out, t_peak, peak in found:
        a = np.abs(sim.u_free[:, i - 1])
        assert t_out == sim.t[np.argmax(a > bound)] and np.all(a[sim.t < t_out] <= bound)
        assert peak == sim.u_free[np.argmax(a), i - 1] and t_peak < sim.diverged_at
    view = InputsView(state=_state_of(r), x_range=Range1d(0, 1))
    lo, hi = view.figure.y_range.start, view.figure.y_range.end
    assert -1.4 * bound <= lo < -S and S < hi <= 1.4 * bound          # the limits in view, the scale padded
    assert 2 * min(r.values["S1"], r.values["S2"]) >= 0.1 * (hi - lo)                  # and readable
    assert view.off_scale.visible and view.off_scale.text == off_scale_label(r)
    i, t_out, _, peak = found[-1]
    assert f"u{i}\u2032 from {t_out:.2f} s" in view.off_scale.text
    said = inputs_description(r)
    assert f"Shown on \u00b1{bound:g}" in said and f"u{i}\u2032 leaves it at {t_out:.2f} s" in said
    assert f"{abs(peak):,.0f}".replace(",", " ") in said
    assert said.index("The run diverged") < said.index("Shown on")


def test_a_run_that_does_not_diverge_keeps_every_curve_in_view(cases):
    from app.words import inputs_scale, off_scale_label

    for name in ("two faults", "infeasible", "ftc off"):
        assert inputs_scale(cases[name]) is None and off_scale_label(cases[name]) == "", name
        assert "Shown on" not in inputs_description(cases[name]), name


def _state_of(r):
    state = DashboardState()
    assert state.update(**{k: r.values[k] for k in ("fa1", "fa2", "ta1", "ta2")}), state.message
    assert state.result.sim.diverged_at == r.sim.diverged_at
    return state
