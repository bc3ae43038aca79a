"""Presets and replanning: a preset loads its scenario and its note (gone once a slider moves), the
Figs. 6–7 preset replans from any state, replanning by its button changes badge and reference, and
automatic replanning is a switch named by its state."""
from __future__ import annotations

import pytest

from pagetools import (FA2, FTC, act, badge_text, button, click_button, figure_title, finite, press_slider,
                       screenshot_page, slider, slider_value, source_column, wait_badge, wait_changed, wait_class,
                       wait_rows)

pytestmark = pytest.mark.browser


def share_outside(values: list[float], S: float) -> float:
    """Share of the plotted samples beyond ``±S``."""
    return sum(abs(v) > S for v in values) / len(values)


def test_a_preset_loads_with_its_note_until_a_slider_moves(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    note = page.locator(".ftc-preset-note", has_text="a new target is proposed")
    assert act(page, lambda: click_button(page, "Severe")) == "applied"
    wait_class(page, "severe")
    assert slider_value(page, FA2) == "0.30"
    wait_rows(page, "regions_new_target", 1)                           # the target it proposes, drawn
    note.wait_for()
    screenshot_page(page, assets_dir / "severe.png")
    assert press_slider(page, "Fault time T_a,2 [s]", "ArrowRight") == "applied"   # no longer the preset
    note.wait_for(state="hidden")
    assert page.locator(".ftc-preset-note", has_text="Severe").count() == 0
    assert errors == []


@pytest.mark.stock
def test_figs_6_7_preset_replans_from_any_state(open_dashboard):
    # issue 7, item 7: from the defaults, with FTC off, and after another replanned run
    page, errors = open_dashboard()
    for before in (None, "ftc off", "Dynamically severe"):
        if before == "ftc off":
            assert act(page, button(page, f"{FTC}: on").click) == "applied"
            wait_class(page, "ftc off")
        elif before:                                                  # another replanned run first
            assert act(page, lambda: click_button(page, before)) == "applied"
            assert act(page, lambda: click_button(page, "Apply replanning")) == "applied"
            wait_badge(page, "replanned")
            assert slider(page, "Target F1(T_f)")["value"] == 2.0
        assert act(page, lambda: click_button(page, "Figs. 6–7")) == "applied"
        assert slider(page, "Target F1(T_f)")["value"] == 3.5         # the README's set-up
        assert slider(page, "Fault amplitude F_a,1")["value"] == pytest.approx(-0.7)
        assert slider(page, "Fault time T_a,1 [s]")["value"] == 1
        wait_class(page, "dynamically severe")
        assert "replanned: arrival" in badge_text(page)
        with_ = finite(source_column(page, "compare_source", "u1_with"))
        without = finite(source_column(page, "compare_source", "u1_without"))
        assert with_ and without and with_ != without                  # the comparison is drawn
        assert figure_title(page, "compare_fig")["text"] == "u': replanned vs. original plan"
        # the plotted original plan cuts u1' for a good part of the run, the replanned one hardly ever
        S1 = slider(page, "Saturation S1 of u1")["value"]
        assert share_outside(without, S1) > 0.1 and share_outside(with_, S1) < 0.01
    assert errors == []


@pytest.mark.stock
def test_replan_button_changes_badge_and_reference(open_dashboard, assets_dir):
    page, errors = open_dashboard()
    assert act(page, lambda: click_button(page, "Dynamically severe")) == "applied"
    wait_class(page, "dynamically severe")
    before_badge = badge_text(page)
    reference = source_column(page, "outputs_source", "F1_ref")
    click_button(page, "Apply replanning")
    wait_badge(page, "replanned")
    assert badge_text(page) != before_badge
    new_reference = wait_changed(page, "outputs_source", "F1_ref", reference)
    original = source_column(page, "outputs_source", "F1_orig")
    assert new_reference != reference
    assert original == pytest.approx(reference, nan_ok=True)        # the original plan, dashed
    assert any(v == v for v in source_column(page, "compare_source", "u1_with"))   # comparison filled
    assert errors == []
    screenshot_page(page, assets_dir / "replanning.png")


def test_automatic_replanning_is_a_switch_named_by_its_state(open_dashboard):
    page, errors = open_dashboard()
    assert button(page, "Replan automatically: off").count() == 1
    assert act(page, lambda: click_button(page, "Replan automatically: off")) == "applied"
    button(page, "Replan automatically: on").wait_for()
    wait_badge(page, "plan kept, no adaptation needed")               # it replans, and says so
    assert button(page, "Apply replanning").is_disabled()
    assert errors == []
