"""The sidebar's widgets come from the scenario's parameters: their labels, the slider formats from the steps."""
from __future__ import annotations

import panel as pn
import param
import pytest

from app.controls import ADVANCED, SECTIONS, Controls, step_format
from app.state import DashboardState
from app.export import run_csv
from app.widgets import ReleaseSlider, WholeNumberInput
from ftc_core import Scenario


@pytest.mark.parametrize("step, fmt", [(1.0, "0"), (0.5, "0[.]0"), (0.1, "0[.]0"), (0.05, "0[.]00"),
                                       (0.01, "0[.]00"), (0.005, "0[.]000"), (0.001, "0[.]000"), (1e-4, "0[.]0000")])
def test_slider_format_has_the_decimals_of_the_step(step, fmt):
    assert step_format(step) == fmt
    assert step_format(step, 3.0) == fmt                       # a value on the grid adds none


def test_slider_format_shows_a_value_off_the_grid_in_full():
    assert step_format(0.1, 2.25) == "0[.]00"                  # K3 = 2.25 on a 0.1 grid, not "2.3"


def test_every_widget_shows_its_parameters_label():
    controls = Controls(state=DashboardState())
    assert set(controls.widgets) == {n for names in SECTIONS.values() for n in names} | set(ADVANCED)
    for name, widget in controls.widgets.items():
        p = Scenario.param[name]
        assert (widget.label if isinstance(widget, pn.widgets.Toggle) else widget.name).startswith(p.label)
        assert widget.value == getattr(controls.state.scenario, name)
        if isinstance(widget, ReleaseSlider):
            assert widget.format == step_format(p.step, p.default)
    assert isinstance(controls.widgets["seed"], WholeNumberInput)
    assert controls.widgets["ftc"].label == "Fault compensation (FTC): on"


def release(widget, value) -> None:
    """What the browser does when a slider is released at ``value``."""
    with param.edit_constant(widget):
        widget.param.update(value=value, value_throttled=value)


@pytest.mark.parametrize("name", ["Tf", "Tf_max", "T_end", "t_start", "T_win", "Ts", "S1", "S2", "eps1", "eps2",
                                  "loss1", "loss2", "F1_start", "K3", "noise"])
def test_both_ends_of_every_slider_are_accepted(name):
    # issue 7, item 5: no end of a slider is an exclusive bound or a value the combinations refuse
    controls = Controls(state=DashboardState())
    w = controls.widgets[name]
    for end in (w.start, w.end):
        probe = controls.state.scenario.copy(**{name: end})
        probe.validate()                                       # raises if the end were invalid


def test_ranges_follow_the_other_parameters():
    controls = Controls(state=DashboardState())
    w, state = controls.widgets, controls.state
    assert w["Tf"].end == 15.0                                  # min(T_end - t_start, Tf_max) = min(19, 15)
    release(w["Tf_max"], 10.0)
    assert state.result.values["Tf_max"] == 10.0 and w["Tf"].end == 10.0
    release(w["T_end"], 12.0)
    assert w["Tf"].end == 10.0 and w["t_start"].end == pytest.approx(6.0)   # T_end - Tf = 12 - 6
    assert w["eps1"].end == pytest.approx(0.5) and w["S1"].start == pytest.approx(0.1)
    release(w["S1"], 0.3)
    assert w["eps1"].end == pytest.approx(0.29)                 # eps1 < S1, on the grid of its step


def test_a_refused_release_puts_the_slider_back():
    controls = Controls(state=DashboardState())
    w, state = controls.widgets, controls.state
    release(w["F2_target"], 5.0)                                # diverges: shown, not refused (issue 18, item 2)
    assert state.message == "" and state.result.sim.status == "diverged"
    assert w["F2_target"].value == state.scenario.F2_target == state.result.values["F2_target"] == 5.0
    state.update(Tf=30.0)                                       # beyond T_end - t_start: refused
    assert "Desired transfer time T_f [s]" in state.message and w["Tf"].value == 6.0


@pytest.mark.parametrize("name, dragged, kept", [("fa2", -0.020000000000000018, -0.02), ("fa1", 0.3999999999999999, 0.4),
                                                 ("noise", 0.013000000000000001, 0.013), ("Ts", 0.0024000000000000002, 0.0024)])
def test_a_slider_value_enters_on_its_steps_grid(name, dragged, kept):
    # issue 18, item 3: a mouse drag wrote ?fa2=-0.020000000000000018 into the scenario, the URL and the CSV
    controls = Controls(state=DashboardState())
    w, state = controls.widgets, controls.state
    release(w[name], dragged)
    assert state.message == ""
    assert repr(state.scenario.param.values()[name]) == repr(kept) == repr(state.result.values[name])
    assert w[name].value == pytest.approx(kept, abs=1e-12)     # the browser's float, not echoed back
    assert f"# {name} = {kept!r}\n" in run_csv(state.result).getvalue()


@pytest.mark.parametrize("dragged, kept, sent_back", [(0.30000000000000004, 0.3, False), (0.3999999999999999, 0.4, False),
                                                     (0.304, 0.3, True), (20.0, 0.3, True)])
def test_a_slider_is_set_back_only_if_it_showed_something_else(dragged, kept, sent_back):
    # a release at the browser's float of a step (start + k step) is not echoed: the echo was a message of
    # its own before the result's; a release off the grid (0.304) or beyond the range (20, refused) is put back
    controls = Controls(state=DashboardState())
    w, state = controls.widgets["fa1"], controls.state
    values = []
    w.param.watch(lambda e: values.append(e.new), "value")
    release(w, dragged)
    assert state.scenario.fa1 == kept and (state.message != "") == (dragged == 20.0)
    assert (values != [dragged]) == sent_back, values
    assert w.value == pytest.approx(state.scenario.fa1, abs=1e-12)


@pytest.mark.parametrize("typed", [-5, 4294967296, 1.5])
def test_a_number_box_never_shows_what_the_scenario_does_not_hold(typed):
    # issue 18, item 4: -5 or 4294967296 stayed in the seed box while the scenario kept 0, with no message
    controls = Controls(state=DashboardState())
    box, state = controls.widgets["seed"], controls.state
    box.value = typed
    assert state.scenario.seed == 0 and box.value == 0
    assert "Noise seed" in state.message and "whole number in [0, 4294967295]" in state.message
    box.value = 7.0                                             # a whole number, as the browser's box sends it
    assert state.scenario.seed == 7 and isinstance(state.scenario.seed, int) and state.message == ""


@pytest.mark.parametrize("typed", [1000, 1, -3, 2.5])
def test_the_campaign_boxes_hold_only_what_they_run(typed):
    # issue 18, item 4: "points per axis" 1000, 1, -3: the box showed it, the info said 121 cases
    from app.views.campaign import CampaignView

    view = CampaignView(state=DashboardState())
    view.points.value = typed
    assert view.points.value == 11 and len(view.campaign()) == 121
    assert f"Points per axis = {typed:g} is not allowed: it must be a whole number in [2, 25]" in view.info.object
    view.points.value = 3
    assert len(view.campaign()) == 9 and "9 cases" in view.info.object


def test_toggle_turns_ftc_off_and_says_so():
    controls = Controls(state=DashboardState())
    controls.widgets["ftc"].value = False
    assert controls.state.result.values["ftc"] is False
    assert controls.widgets["ftc"].label == "Fault compensation (FTC): off"


def test_preset_note_clears_when_the_scenario_leaves_the_preset():
    controls = Controls(state=DashboardState())
    controls.load_preset("severe")
    assert controls.note.object.startswith("**Severe:**")
    release(controls.widgets["fa2"], 0.25)
    assert controls.note.object == ""


def test_the_page_rules_are_the_librarys_and_its_budget():
    """One table (app.compute.PAGE_RULES) refuses a page's request and gives the sliders' ranges."""
    from app.compute import PAGE_MAX_SAMPLES, PAGE_MAX_WINDOW, PAGE_RULES, check_page
    from app.controls import _RANGE_DEPENDS
    from app.ranges import slider_range

    v = {**Scenario.defaults(), "T_end": 20.0, "Ts": 1e-3, "T_win": 0.1}
    assert Scenario.allowed_range("T_end", v, PAGE_RULES).hi == pytest.approx(PAGE_MAX_SAMPLES * 1e-3)
    assert Scenario.allowed_range("Ts", v, PAGE_RULES).lo == pytest.approx(max(20.0 / PAGE_MAX_SAMPLES,
                                                                               0.1 / PAGE_MAX_WINDOW))
    assert slider_range(v, "T_win", soft=False)[1] <= PAGE_MAX_WINDOW * 1e-3 + 1e-12
    assert set(_RANGE_DEPENDS) == set(Scenario.range_dependencies(rules=PAGE_RULES))
    check_page(Scenario(**v))                                   # within the budget: accepted
    with pytest.raises(ValueError, match=r"Simulated time .* samples exceeds the page's budget of 200000"):
        check_page(Scenario(**{**v, "T_end": 300.0}))           # 300 000 samples
    with pytest.raises(ValueError, match=r"per window exceeds the page's budget of 2000"):
        check_page(Scenario(**{**v, "Ts": 1e-5, "T_end": 1.0, "T_win": 0.1, "Tf": 0.5, "t_start": 0.0}))


def _registered(registry: dict, name: str, entry):
    """``registry[name] = entry`` for one test; on leaving, the entry goes and ``Scenario``'s selectors
    follow (their ``objects`` are refreshed from the registries)."""
    registry[name] = entry
    try:
        yield
    finally:
        del registry[name]
        for p in ("estimator", "family"):
            Scenario.param[p].choices()


@pytest.fixture
def own_estimator():
    from ftc_core import ESTIMATORS, EstimatorForm

    kernel = ESTIMATORS["kernel"]
    yield from _registered(ESTIMATORS, "kernel_again", EstimatorForm(
        "kernel_again", kernel.build, "the kernel under a name of its own", jacobi_N=kernel.jacobi_N))


@pytest.fixture
def own_family():
    from ftc_core import FAMILIES, QUINTIC, ReferenceFamily

    yield from _registered(FAMILIES, "smooth", ReferenceFamily("smooth", QUINTIC.shape, "the quintic again"))


def test_an_estimator_registered_after_import_is_a_choice_of_the_page(own_estimator):
    # issue 34: Scenario's selectors read the registry when needed, not a copy made at import; the entry
    # is a value of the scenario, an option and a line of the tooltip of the page's select, a link's value,
    # and the page runs it (its delay and cutoff from the registry's jacobi_N)
    from app.compute import estimator_figures
    from app.query import parse_value

    select = make_widget_of("estimator")
    assert select.options[-1] == "kernel_again" and "'kernel_again' (the kernel under a name" in select.description
    assert parse_value(Scenario.param.estimator, "kernel_again") == "kernel_again"
    state = DashboardState()
    assert state.update(estimator="kernel_again") and state.message == ""
    assert state.result.sim.scenario["estimator"] == "kernel_again"
    assert (state.result.delay, state.result.cutoff) == estimator_figures("kernel", 0.1, 1e-3)


def test_a_reference_family_registered_after_import_is_a_choice_of_the_page(own_family):
    from ftc_core import FrozenScenario

    select = make_widget_of("family")
    assert select.options == ["bezier", "quintic", "smooth"] and "'smooth' (the quintic again)" in select.description
    assert FrozenScenario({"family": "smooth"})["family"] == "smooth"
    state = DashboardState()
    assert state.update(family="smooth") and state.message == ""
    assert state.result.sim.scenario["family"] == "smooth"
    with pytest.raises(ValueError, match="family"):
        Scenario(family="spline")                                    # a name of no registry entry


def make_widget_of(name: str):
    from app.controls import make_widget

    return make_widget(name, Scenario.defaults())
